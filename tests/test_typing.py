"""Issue 29: ``@overload`` on ``engine``: an IDE (here mypy) knows what ``contour3d``,
``draw_scene`` and ``parametric3d`` return for each engine, and no public function returns
``Any``."""

from __future__ import annotations

import inspect
import textwrap
import typing
from pathlib import Path

import misc3d

SNIPPET = """
import numpy as np
import misc3d
v = np.zeros((3, 3, 3))
reveal_type(misc3d.contour3d(v, 0.5, engine="none"))
reveal_type(misc3d.contour3d(v, 0.5, draw=False))
reveal_type(misc3d.contour3d(v, 0.5, engine="standard"))
reveal_type(misc3d.contour3d(v, 0.5))
reveal_type(misc3d.draw_scene([], engine="view"))
reveal_type(misc3d.draw_scene([]))
reveal_type(misc3d.parametric3d(np.cos, np.sin, np.cos, umin=0, umax=1, vmin=0, vmax=1, engine="none"))
reveal_type(misc3d.parametric3d(np.cos, np.sin, np.cos, umin=0, umax=1, vmin=0, vmax=1, engine="grid"))
reveal_type(misc3d.parametric3d(np.cos, np.sin, np.cos, umin=0, umax=1, vmin=0, vmax=1))
"""

WANT = [
    "misc3d._scene.Triangles3D | list[misc3d._scene.Triangles3D]",
    "misc3d._scene.Triangles3D | list[misc3d._scene.Triangles3D]",
    "misc3d._image.Image",
    "misc3d.view.Viewer",
    "misc3d.view.Viewer",
    "misc3d._image.Image",
    "misc3d._scene.Triangles3D",
    "misc3d._image.Image",
    "misc3d.view.Viewer",
]


def test_overloads_on_engine(tmp_path: Path) -> None:
    from mypy import api

    src = tmp_path / "snippet.py"
    src.write_text(textwrap.dedent(SNIPPET))
    out, err, code = api.run([str(src), "--python-version", "3.11", "--no-incremental"])
    got = [ln.split("Revealed type is ")[1].strip('"') for ln in out.splitlines() if "Revealed type" in ln]
    assert got == WANT, out + err


def test_no_public_function_returns_any() -> None:
    bad = []
    for name in misc3d.__all__:
        obj = getattr(misc3d, name)
        if not callable(obj) or isinstance(obj, type):
            continue
        ret = inspect.unwrap(obj).__annotations__.get("return")
        if ret is None or ret in ("Any", typing.Any):
            bad.append(name)
    assert not bad, bad
