"""The README's and the documentation's pictures: ``python3 examples/readme_images.py``.

Renders a few of the gallery's examples at 280 x 280 (software renderer) and one screenshot of
the interactive viewer (headless, on Mesa's lavapipe where there is no GPU) into
``docs/images/``. Run it again after a change that alters the pictures, and commit the PNGs.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import misc3d  # noqa: E402

OUT = HERE.parent / "docs" / "images"
SIZE = 280

#: picture name -> (example module, example name)
PICTURES = {
    "nmix3_nested": ("contour3d_examples", "contour3d_ex2_nmix3_alpha"),
    "teapot_metal_smooth2": ("teapot_examples", "teapot_metal_heatcolor2_smooth2"),
    "slices3d": ("slices3d_examples", "slices3d_ex2_fmri_overlay"),
    "ball_corner_removed": ("contour3d_examples", "contour3d_ex1_ball_corner_removed"),
    "volcano_persp_depth": ("surfaces_examples", "drawScene_volcano_persp_depth0.4"),
    "revolution_shiny": ("surfaces_examples", "parametric3d_ex3_revolution_shiny"),
    "kde3d_quakes": ("kde3d_examples", "kde3d_quakes"),
    "teapot_nested_wire": ("teapot_examples", "teapot_nested_wire"),
    "separate_components": ("contour3d_examples", "contour3d_ex4_separate"),
    "image3d_sprites": ("image3d_examples", "image3d_nmix3"),
}


def _example(module: str, name: str):  # type: ignore[no-untyped-def]
    for ex in importlib.import_module(module).EXAMPLES:
        if ex.name == name:
            return ex
    raise KeyError(f"{module} has no example {name!r}")


def render(name: str, module: str, example: str) -> Path:
    """Renders one gallery example to ``docs/images/NAME.png``."""
    result = _example(module, example).run()
    if isinstance(result, misc3d.Image):
        img = result  # slices3d's three-plane layout: its own size
    else:
        scene, kwargs = result
        img = misc3d.draw_scene(scene, width=SIZE, height=SIZE, **kwargs)
    return Path(img.save(OUT / f"{name}.png"))


def viewer_screenshot() -> Path:
    """The interactive viewer's picture of the nested nmix3 contours, taken headless."""
    os.environ.setdefault("MISC3D_VIEW", "offscreen")
    scene, _ = _example("contour3d_examples", "contour3d_ex2_nmix3_alpha").run()
    v = misc3d.draw_scene_view(scene)
    try:
        with tempfile.TemporaryDirectory() as d:
            shot = v.screenshot(Path(d) / "viewer.png", SIZE, SIZE)
            target = OUT / "viewer.png"
            target.write_bytes(shot.read_bytes())
    finally:
        v.close()
    return target


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, (module, example) in PICTURES.items():
        print(render(name, module, example))
    print(viewer_screenshot())
    return 0


if __name__ == "__main__":
    sys.exit(main())
