"""No PanicException is reachable from Python: every public function, called with hostile
arguments, returns or raises an ordinary exception (issue 28)."""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import misc3d

try:  # PyO3's panic type (a BaseException): never to be raised
    from pyo3_runtime import PanicException  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - the module exists once a panic was converted
    PanicException = None


def _hostile_arrays() -> list[Any]:
    """Arrays of every awkward kind: empty and one-long axes, odd dtypes, strides, specials."""
    g = np.linspace(-1, 1, 6)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    ball = x * x + y * y + z * z
    specials = ball.copy()
    specials[::2, ::3, 1] = np.nan
    specials[1::3, ::2, ::4] = np.inf
    specials[0, 0, :] = -np.inf
    out: list[Any] = [
        ball,
        specials,
        specials.astype(np.float32),
        specials.astype(np.float16),
        ball.astype(np.complex128),
        ball.astype(object),
        (ball > 0.5),
        (ball * 100).astype(np.int8),
        (ball * 100).astype(np.uint64),
        (ball * 100).astype(">i4"),
        np.asfortranarray(ball),
        ball[::-1, ::2, ::-3],
        np.zeros((0, 4, 4)),
        np.zeros((1, 1, 1)),
        np.zeros((2, 1, 2)),
        np.zeros((4, 4)),
        np.zeros((2, 2, 2, 2, 2)),
        np.full((3, 3, 3), np.nan),
        np.full((3, 3, 3), np.inf),
        np.full((3, 3, 3), 1e308),
        np.array(5.0),
        [],
        [[[1, 2], [3, 4]], [[5, 6], [7, 8]]],
        "abc",
        None,
        object(),
    ]
    return out


HOSTILE_SCALARS: list[Any] = [
    None, 0, -1, 1, 2, 2**31, 2**63, -(2**63), 10**30, 0.5, -0.0, math.nan, math.inf,
    -math.inf, 1e308, True, "3", "", b"x", [], [1, 2, 3], (np.nan,), np.float32(np.nan),
    np.int64(-5), object(), lambda *a: None, lambda *a: 1 / 0, {"a": 1},
]  # fmt: skip


def _call(f: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
    """Calls f; any Exception is fine, a panic (a BaseException) is not."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            f(*args, **kwargs)
        except Exception:
            pass
        except BaseException as e:  # noqa: BLE001 - the point of the test
            if PanicException is not None and isinstance(e, PanicException):
                pytest.fail(f"PanicException from {f.__name__}({args!r:.200}, {kwargs!r:.200}): {e}")
            if "Panic" in type(e).__name__:
                pytest.fail(f"{type(e).__name__} from {f.__name__}: {e}")
            raise


@pytest.fixture(autouse=True)
def _small_limit() -> Any:
    with misc3d.output_limit(256 << 20):
        yield


def test_contour_functions_survive_hostile_arrays_and_levels() -> None:
    arrays = _hostile_arrays()
    levels: list[Any] = [0.5, [0.2, 0.5, 0.5, 3.0, -9.0], [], np.nan, np.inf, "4", None,
                         np.linspace(0, 3, 500), [[0.5]], 10**400 if False else 1e308]  # fmt: skip
    masks: list[Any] = [None, True, np.zeros((6, 6, 6), bool), lambda x, y, z: x > 0,
                        lambda x, y, z: np.inf * x, lambda x, y, z: 1 / 0, [None, None],
                        np.zeros((2, 2))]  # fmt: skip
    colours: list[Any] = ["red", lambda x, y, z: 1 / 0, lambda x, y, z: ["red"], "nocolour",
                          np.full((3,), np.nan), (2.0, -1.0, 0.5)]  # fmt: skip
    for vol, lev in itertools.product(arrays, levels):
        _call(misc3d.contour3d, vol, lev, engine="none")
        _call(misc3d.compute_contour3d, vol, level=lev)
    for m, c in itertools.product(masks, colours):
        _call(misc3d.contour3d, arrays[1], 0.5, mask=m, color=c, engine="none")
        _call(misc3d.contour3d, arrays[1], 0.5, mask=m, color=c, engine="standard",
              width=16, height=16)  # fmt: skip
    for s in HOSTILE_SCALARS:
        _call(misc3d.contour3d, arrays[0], 0.5, smooth=s, engine="standard", width=16, height=16)
        _call(misc3d.contour3d, arrays[0], 0.5, alpha=s, engine="none")
        _call(misc3d.contour3d, arrays[0], 0.5, x=s, engine="none")


def _mesh() -> misc3d.Triangles3D:
    return misc3d.contour3d(_hostile_arrays()[0], 0.5, engine="none")


def test_scene_functions_survive_hostile_arguments(tmp_path: Path) -> None:
    m = _mesh()
    bad_vertices: list[Any] = [np.full((3, 3), np.nan), np.zeros((0, 3)), np.zeros((3, 2)),
                               np.zeros((4, 3)).astype(object), "x", None]  # fmt: skip
    bad_faces: list[Any] = [np.array([[0, 1, -1]]), np.array([[0, 1, 2**40]]),
                            np.array([[0.5, 1, 2]]), np.zeros((1, 4), int), None]  # fmt: skip
    for v, f in itertools.product(bad_vertices, bad_faces):
        _call(misc3d.Triangles3D, v, f)
        _call(misc3d.make_triangles, v, f)
    for s in HOSTILE_SCALARS:
        for key in ("width", "height", "scale", "distance", "smooth", "line_width", "screen",
                    "light", "xlim", "bg", "file", "aspect", "add", "r_mat"):  # fmt: skip
            _call(misc3d.draw_scene, m, engine="standard", **{key: s})
        _call(misc3d.translate_triangles, m, s)
        _call(misc3d.scale_triangles, m, s)
        _call(misc3d.transform_triangles, m, s)
        _call(misc3d.update_triangles, m, color=s)
        _call(misc3d.update_triangles, m, material=s)
        _call(misc3d.export_scene, m, tmp_path / "x.ply", format=s)
        _call(misc3d.export_scene, s, tmp_path / "x.ply")
        _call(misc3d.export_scene, m, s)
        for fn in (misc3d.heat_colors, misc3d.rainbow, misc3d.gray_colors, misc3d.topo_colors,
                   misc3d.terrain_colors, misc3d.cm_colors):  # fmt: skip
            _call(fn, s)
        _call(misc3d.phong_lighting, s, s, s, s)
        _call(misc3d.Image, s)
    for target in ("/dev/full", str(tmp_path), str(tmp_path / "missing" / "x.off"), "/proc/x.off"):
        for fmt in ("off", "ply", "glb", "obj", "stl", "asy", "idtf"):
            _call(misc3d.export_scene, m, target, format=fmt)


def test_builders_and_volume_functions_survive_hostile_arguments() -> None:
    arrays = _hostile_arrays()
    for s in HOSTILE_SCALARS:
        _call(misc3d.parametric3d, np.cos, np.sin, lambda u, v: u, umin=0, umax=1, vmin=0,
              vmax=1, n=s, engine="none")  # fmt: skip
        _call(misc3d.parametric3d, s, np.sin, np.cos, umin=s, umax=1, vmin=0, vmax=s,
              engine="none")  # fmt: skip
        _call(misc3d.surface_triangles, s, s, s)
        _call(misc3d.surface_triangles, [0, 1, 2], [0, 1], s)
        _call(misc3d.kde3d, [0.0, 1, 2, 3], [0.0, 1, 2, 3], [0.0, 1, 2, 3], n=s)
        _call(misc3d.kde3d, [0.0, 1, 2, 3], [0.0, 1, 2, 3], [0.0, 1, 2, 3], h=s)
        _call(misc3d.kde3d, s, s, s)
        _call(misc3d.points_tetrahedra, s, s, s)
        _call(misc3d.lines_tetrahedra, s, s, s)
        _call(misc3d.image3d, arrays[0], vlim=s, engine="none")
        _call(misc3d.image3d, arrays[0], jitter=s, engine="none")
        _call(misc3d.image3d, arrays[0], col=s, engine="none")
        _call(misc3d.image3d, arrays[0], radius=s, engine="standard", width=16, height=16)
        _call(misc3d.slices3d, arrays[0], engine="standard", index=s)
        _call(misc3d.slices3d, arrays[0], engine="standard", rlim1=s)
        _call(misc3d.slices3d, arrays[0], engine="standard", width=s)
    for a in arrays:
        _call(misc3d.image3d, a, engine="none")
        _call(misc3d.slices3d, a, engine="standard")
        _call(misc3d.slices3d, arrays[0], a, engine="standard")
        _call(misc3d.kde3d, a, a, a, n=4)
        _call(misc3d.points_tetrahedra, a, a, a)
