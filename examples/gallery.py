"""The gallery: every example of misc3d's manual, rendered beside misc3d's own picture.

Usage: ``python examples/gallery.py [OUTDIR]`` (default ``gallery``). For each example it prints
the meshes' statistics, exports the scene (``OUTDIR/meshes/NAME.glb``), renders it with the
software renderer (``OUTDIR/NAME.png``) and writes ``OUTDIR/index.html`` (and ``OUTDIR/index.md`` for the documentation) with misc3d's picture
(from ``tests/reference/images``) beside ours. Exits with status 1 if any example fails.
"""

from __future__ import annotations

import html
import importlib
import shutil
import sys
import time
import traceback
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import misc3d  # noqa: E402

TOPICS = [
    "contour3d_examples",
    "surfaces_examples",
    "teapot_examples",
    "kde3d_examples",
    "slices3d_examples",
    "image3d_examples",
]


def _reference_images() -> Path | None:
    """misc3d's own pictures (``tests/reference/images``, 600 x 600, drawn by misc3d 0.9-1)."""
    p = HERE.parent / "tests" / "reference" / "images"
    return p if p.is_dir() else None


def _stats(scene: Any) -> str:
    parts = []
    for m in misc3d._parts.scene_list(scene):
        if isinstance(m, misc3d.Triangles3D):
            c = m.edge_census()
            parts.append(
                f"{len(m)} triangles, {len(m.vertices)} vertices, area {m.area():.5f}, "
                f"boundary/manifold/non-manifold edges {c['boundary']}/{c['manifold']}/"
                f"{c['nonmanifold']}, Euler {c['euler']}"
            )
        else:
            parts.append(repr(m))
    return "; ".join(parts)


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "gallery")
    (out / "meshes").mkdir(parents=True, exist_ok=True)
    (out / "misc3d").mkdir(exist_ok=True)
    refs = _reference_images()
    rows: list[str] = []
    md: list[str] = []
    failures = 0
    for topic in TOPICS:
        mod = importlib.import_module(topic)
        for ex in mod.EXAMPLES:
            t0 = time.perf_counter()
            try:
                result = ex.run()
                if isinstance(result, misc3d.Image):
                    img, stats = result, ""
                else:
                    scene, kwargs = result
                    stats = _stats(scene)
                    tris = [m for m in misc3d._parts.scene_list(scene)
                            if isinstance(m, misc3d.Triangles3D)]
                    if tris:
                        misc3d.export_scene(tris, str(out / "meshes" / f"{ex.name}.glb"))
                    img = misc3d.draw_scene(scene, width=600, height=600, **kwargs)
                img.save(str(out / f"{ex.name}.png"))
                dt = time.perf_counter() - t0
                print(f"ok   {ex.name:45s} {dt * 1000:8.1f} ms  {stats}")
            except Exception:  # noqa: BLE001 - report every failing example, then fail
                failures += 1
                print(f"FAIL {ex.name}")
                traceback.print_exc()
                continue
            ref_html = "<td>(no misc3d picture)</td>"
            ref_md = "(no picture by misc3d)"
            if refs is not None and ex.ref and (refs / ex.ref).exists():
                shutil.copy(refs / ex.ref, out / "misc3d" / ex.ref)
                ref_html = f'<td><img src="misc3d/{html.escape(ex.ref)}" width="300"></td>'
                ref_md = f"![misc3d 0.9-1's picture of {ex.name}](misc3d/{ex.ref})"
            md.append(
                f"## {ex.name}\n\n```{{code-block}} r\n:force:\n\n{ex.r_code}\n```\n\n{stats}\n\n"
                f"| misc3d (Python) | misc3d 0.9-1 (R) |\n|---|---|\n"
                f"| ![{ex.name}]({ex.name}.png) | {ref_md} |\n"
            )
            rows.append(
                f"<tr><td><b>{html.escape(ex.name)}</b><pre>{html.escape(ex.r_code)}</pre>"
                f"<small>{html.escape(stats)}</small></td>"
                f'<td><img src="{html.escape(ex.name)}.png" width="300"></td>{ref_html}</tr>'
            )
    (out / "index.html").write_text(
        "<!doctype html><meta charset='utf-8'><title>misc3d gallery</title>"
        "<h1>misc3d gallery: the seed manual's examples</h1>"
        "<table border='1' cellpadding='4'><tr><th>example</th><th>misc3d (Python)</th>"
        "<th>misc3d 0.9-1 (R)</th></tr>" + "".join(rows) + "</table>"
    )
    (out / "index.md").write_text(
        "# Gallery\n\nEvery example of misc3d's manual, drawn by this package's software "
        "renderer (left) beside the picture misc3d 0.9-1 draws in R (right). The R code is "
        "misc3d's; each example's Python is in the repository's `examples/` folder.\n\n"
        + "\n".join(md)
    )
    n = len(rows)
    print(f"{n} examples rendered, {failures} failed; open {out / 'index.html'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
