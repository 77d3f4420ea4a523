"""Property-based tests of the Python API (issue 28), with Hypothesis.

Every call either returns a valid result (finite vertices, indices in range, a closed
2-manifold where the field is finite inside the grid) or raises a documented exception
(``TypeError``, ``ValueError``, ``MemoryError``, ``OSError``) naming the argument.

Profiles: ``ci`` (the default: 60 examples per test, no deadline) and ``long``
(``MISC3D_HYPOTHESIS=long``; ``MISC3D_HYPOTHESIS_EXAMPLES=N`` sets the count), e.g.::

    MISC3D_HYPOTHESIS=long MISC3D_HYPOTHESIS_EXAMPLES=5000 python -m pytest tests/test_hypothesis.py

Failures Hypothesis found are kept below as ``@example`` regression cases.
"""

from __future__ import annotations

import os
import re
import warnings
from collections import Counter
from typing import Any

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

import misc3d  # noqa: E402

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
settings.register_profile(
    "long",
    max_examples=int(os.environ.get("MISC3D_HYPOTHESIS_EXAMPLES", "5000")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile(os.environ.get("MISC3D_HYPOTHESIS", "ci"))

#: The exceptions the API documents for bad input.
DOCUMENTED = (TypeError, ValueError, MemoryError)
#: The argument names an error message may start with.
NAMED = re.compile(r"^(f|vol|level|x|y|z|mask|color|color2|alpha|smooth|fill|material|"
                   r"col_mesh|x, y|v|n|u|u, v|umin|umax|vmin|vmax|maxvol|width|height|"
                   r"scene|path|format|h|lims)\b")  # fmt: skip

REAL_DTYPES = [np.float64, np.float32, np.float16, np.int8, np.int16, np.int32, np.int64,
               np.uint8, np.uint16, np.uint32, np.uint64, np.bool_]  # fmt: skip


def _closed_manifold(faces: np.ndarray) -> bool:
    if len(faces) == 0:
        return True
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    und = Counter(map(tuple, np.sort(directed, axis=1).tolist()))
    dirs = Counter(map(tuple, directed.tolist()))
    return all(c == 2 for c in und.values()) and max(dirs.values()) == 1


@st.composite
def volumes(draw: Any) -> np.ndarray:
    shape = draw(st.tuples(*[st.integers(0, 7)] * 3))
    dtype = draw(st.sampled_from(REAL_DTYPES))
    if np.dtype(dtype).kind == "f":
        elems = st.floats(-4, 4, width=min(64, np.dtype(dtype).itemsize * 8)) | st.sampled_from(
            [np.nan, np.inf, -np.inf]
        )
    elif dtype is np.bool_:
        elems = st.booleans()
    else:
        info = np.iinfo(dtype)
        elems = st.integers(max(int(info.min), -100), min(int(info.max), 100))
    a = draw(hnp.arrays(dtype, shape, elements=elems))
    order = draw(st.sampled_from(["C", "F", "flip", "step"]))
    if order == "F":
        a = np.asfortranarray(a)
    elif order == "flip":
        a = a[::-1, :, ::-1]
    elif order == "step":
        big = np.repeat(a, 2, axis=1)
        a = big[:, ::2, :]
    if draw(st.booleans()) and a.dtype.itemsize > 1:
        a = a.astype(a.dtype.newbyteorder(">"))
    return a


levels_st = st.one_of(
    st.floats(-5, 5, allow_nan=False),
    st.lists(st.floats(-5, 5, allow_nan=False), min_size=0, max_size=5),
    st.sampled_from([np.nan, np.inf, -np.inf, [0.5, 0.5], [3.0, -1.0, 0.0]]),
)


def _check_error(e: Exception) -> None:
    assert isinstance(e, DOCUMENTED), f"undocumented {type(e).__name__}: {e}"
    assert NAMED.match(str(e)), f"the message names no argument: {type(e).__name__}: {e}"


def _check_mesh(m: misc3d.Triangles3D, vol: np.ndarray) -> None:
    """Finite vertices and normals, indices inside the vertex array."""
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    assert np.isfinite(v).all()
    if len(f):
        assert f.min() >= 0 and f.max() < len(v)
    assert np.isfinite(m.normals).all()


@given(vol=volumes(), level=levels_st)
@example(vol=np.full((2, 2, 2), np.inf), level=0.0)
@example(vol=np.array([[[np.inf, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, -np.inf]]]), level=0.0)
def test_contour3d_returns_valid_meshes_or_named_errors(vol: np.ndarray, level: Any) -> None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = misc3d.contour3d(vol, level, engine="none")
    except Exception as e:  # noqa: BLE001
        _check_error(e)
        return
    for m in out if isinstance(out, list) else [out]:
        _check_mesh(m, vol)


@st.composite
def padded_volumes(draw: Any) -> tuple[np.ndarray, float]:
    """A finite-or-infinite volume inside a frame of -1 (below the level): its isosurface
    cannot reach the grid's walls, so it must be closed."""
    shape = draw(st.tuples(*[st.integers(1, 6)] * 3))
    dtype = draw(st.sampled_from([np.float64, np.float32]))
    inner = draw(hnp.arrays(dtype, shape, elements=st.floats(-1, 2, width=32) |
                            st.sampled_from([np.inf, -np.inf, 0.5])))  # fmt: skip
    a = np.full(tuple(s + 2 for s in shape), -1.0, dtype=dtype)
    a[1:-1, 1:-1, 1:-1] = inner
    level = draw(st.sampled_from([0.0, 0.5, 1.0, 0.25]))
    return a, level


@given(vl=padded_volumes())
@example(vl=(np.pad(np.full((1, 1, 1), np.inf), 1, constant_values=-1.0), 0.5))
def test_isosurface_inside_the_grid_is_closed(vl: tuple[np.ndarray, float]) -> None:
    vol, level = vl
    m = misc3d.contour3d(vol, level, engine="none")
    assert np.isfinite(m.vertices).all()
    assert _closed_manifold(np.asarray(m.faces)), "not a closed 2-manifold"


@given(
    n=st.one_of(st.integers(-3, 40), st.floats(allow_nan=True), st.text(max_size=2), st.none()),
    lo=st.floats(allow_nan=True, allow_infinity=True),
)
def test_parametric3d_valid_or_named(n: Any, lo: float) -> None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = misc3d.parametric3d(np.cos, np.sin, lambda u, v: u * v, umin=lo, umax=1.0,
                                    vmin=0.0, vmax=2.0, n=n, engine="none")  # fmt: skip
    except Exception as e:  # noqa: BLE001
        _check_error(e)
        return
    assert np.isfinite(m.vertices).all()
    assert np.asarray(m.faces).max() < len(m.vertices)


def _colour_fn(kind: str) -> Any:
    return {
        "raise": lambda x, y, z: 1 / 0,
        "short": lambda x, y, z: ["red"] * max(len(x) - 1, 0),
        "names": lambda x, y, z: ["red" if t > 0 else "blue" for t in x],
        "nan": lambda x, y, z: np.full((len(x), 3), np.nan),
    }[kind]


@given(kind=st.sampled_from(["raise", "short", "names", "nan"]), vol=volumes())
def test_colour_functions_that_misbehave(kind: str, vol: np.ndarray) -> None:
    try:
        m = misc3d.contour3d(vol, 0.5, color=_colour_fn(kind), engine="none")
    except ZeroDivisionError:
        assert kind == "raise"
        return
    except Exception as e:  # noqa: BLE001
        _check_error(e)
        return
    for t in m if isinstance(m, list) else [m]:
        c = np.asarray(t.color)
        assert c.ndim == 2 and c.shape[1] == 4 and np.isfinite(c).all()
        assert ((c >= 0) & (c <= 1)).all()


@given(vol=volumes(), mask_kind=st.sampled_from(["bool", "int", "fn", "inf", "shape", "list"]))
def test_masks(vol: np.ndarray, mask_kind: str) -> None:
    shape = vol.shape
    mask: Any = {
        "bool": np.ones(shape, bool),
        "int": np.zeros(shape, np.int8),
        "fn": lambda x, y, z: x >= 0,
        "inf": lambda x, y, z: np.full(x.shape, np.inf),
        "shape": np.ones((2, 3), bool),
        "list": [np.ones(shape, bool), None],
    }[mask_kind]
    try:
        out = misc3d.contour3d(vol, [0.5, 1.5], mask=mask, engine="none",
                               x=np.arange(shape[0]), y=np.arange(shape[1]),
                               z=np.arange(shape[2]))  # fmt: skip
    except Exception as e:  # noqa: BLE001
        _check_error(e)
        return
    for m in out:
        _check_mesh(m, vol)


@given(pts=hnp.arrays(np.float64, st.integers(0, 30), elements=st.floats(-1e3, 1e3) |
                      st.sampled_from([np.nan, np.inf])), n=st.integers(-1, 12))  # fmt: skip
@example(pts=np.array([1.0, 3.53791753e-274, 0.0, 0.0, 0.0]), n=2)  # inf/NaN densities
def test_kde3d_valid_or_named(pts: np.ndarray, n: int) -> None:
    try:
        gx, gy, gz, d = misc3d.kde3d(pts, pts[::-1], pts, n=n)
    except Exception as e:  # noqa: BLE001
        _check_error(e)
        return
    assert d.shape == (len(gx), len(gy), len(gz)) and np.isfinite(d).all() and (d >= 0).all()
