"""The README's main job: the gallery renders every example of the seed's manual."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_gallery_renders_every_example(tmp_path: Path) -> None:
    sys.path.insert(0, str(EXAMPLES))
    try:
        gallery = importlib.import_module("gallery")
        assert gallery.main(["gallery", str(tmp_path)]) == 0
        names = [ex.name for t in gallery.TOPICS for ex in importlib.import_module(t).EXAMPLES]
    finally:
        sys.path.remove(str(EXAMPLES))
    assert len(names) >= 30
    from PIL import Image

    import misc3d  # noqa: F401  (the package the gallery used)

    for name in names:
        png = tmp_path / f"{name}.png"
        assert png.exists(), name
        a = np.asarray(Image.open(png))
        # something was drawn: at least 2 % of the pixels differ from the most common colour
        # (scenes are drawn at 600 x 600; slices3d's three-plane layout has its own size)
        assert min(a.shape[:2]) >= 300, name
        px = a.reshape(-1, a.shape[-1])
        colours, counts = np.unique(px, axis=0, return_counts=True)
        assert counts.max() <= 0.98 * len(px), name
    html = (tmp_path / "index.html").read_text()
    assert html.count("<tr>") == len(names) + 1
