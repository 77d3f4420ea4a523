"""Small tetrahedra at points and along line segments (misc3d 0.9-1's ``pointsTetrahedra`` and
``linesTetrahedra``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._checks import keyword_names, unexpected_keyword
from ._colors import ColorSpec
from ._scene import Triangles3D

__all__ = ["points_tetrahedra", "lines_tetrahedra"]


def _coords(a: ArrayLike, arg: str) -> NDArray[np.float64]:
    arr = np.asarray(a)
    if arr.dtype.kind not in "fiub":
        raise TypeError(f"{arg}: expected numeric coordinates, got dtype {arr.dtype}")
    return np.asarray(arr, dtype=np.float64)


def _triple(v: Any, arg: str) -> list[float]:
    vals = np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
    if not 1 <= len(vals) <= 3:
        raise ValueError(f"{arg}: expected 1 to 3 numbers (recycled to 3), got {len(vals)}")
    out = [float(vals[i % len(vals)]) for i in range(3)]
    if not all(np.isfinite(s) and s > 0 for s in out):
        raise ValueError(f"{arg}: must be finite and > 0, got {out}")
    return out


_PROPS = ("color2", "alpha", "fill", "col_mesh", "smooth", "material")


def _check_props(props: dict[str, Any], fn: Any) -> None:
    for k in props:
        if k not in _PROPS:
            raise unexpected_keyword(fn.__name__, k, (keyword_names(fn) | set(_PROPS)) - {"props"})


def points_tetrahedra(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    size: float | ArrayLike = 0.01,
    color: ColorSpec | Any = "black",
    **props: Any,
) -> Triangles3D:
    """Small regular tetrahedra centred on data points (misc3d's ``pointsTetrahedra``).

    Useful to show raw data beside a density surface in the standard renderer.

    Parameters
    ----------
    x, y, z : array_like
        Point coordinates, equal lengths (scalars for one point).
    size : float or sequence of up to 3 floats
        Size of each tetrahedron as a multiple of the data range per axis (recycled to 3); with
        a single point, the size itself. An axis with zero range (all points in a plane) uses the
        widest range of the others, where misc3d would make flat, invisible tetrahedra.
    color : colour spec or callable
        Colour of the tetrahedra.
    **props
        Passed to :class:`Triangles3D`: ``color2, alpha, fill, col_mesh, smooth, material``.

    Returns
    -------
    Triangles3D
        4 vertices and 4 outward faces per point; point ``k`` owns vertices and faces
        ``4k .. 4k + 3``.

    Raises
    ------
    ValueError
        Mismatched lengths, non-finite coordinates, ``size`` not positive.

    Examples
    --------
    misc3d 0.9-1's quakes example: each event a small tetrahedron.

    >>> import misc3d
    >>> q = misc3d.datasets.quakes()
    >>> tets = misc3d.points_tetrahedra(q["long"], q["lat"], -q["depth"] / 100, size=0.1,
    ...                                 color="red")
    >>> len(tets), len(tets.vertices)
    (4000, 4000)
    """
    xs, ys, zs = (np.atleast_1d(_coords(a, n)).ravel() for a, n in ((x, "x"), (y, "y"), (z, "z")))
    for arr, name in ((ys, "y"), (zs, "z")):
        if len(arr) != len(xs):
            raise ValueError(
                f"{name}: coordinate vectors must have the same length: x has {len(xs)}, "
                f"{name} has {len(arr)}"
            )
    pts = np.ascontiguousarray(np.column_stack([xs, ys, zs]))
    v, f = _native.tetra_points(pts, _triple(size, "size"))
    _check_props(props, points_tetrahedra)
    return Triangles3D(v, f, color=color, **props)


def _segments(a: ArrayLike, arg: str) -> NDArray[np.float64]:
    arr = _coords(a, arg)
    if arr.ndim == 1 and arr.shape[0] == 2:
        arr = arr.reshape(1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(
            f"{arg}: expected a length-2 vector or a (K, 2) array of segment ends, got shape {arr.shape}"
        )
    return arr


def lines_tetrahedra(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    delta: float | ArrayLike | None = None,
    lwd: float | ArrayLike = 0.01,
    color: ColorSpec | Any = "black",
    **props: Any,
) -> Triangles3D:
    """Lines drawn as small tetrahedra at points along them (misc3d's ``linesTetrahedra``).

    Points are placed along each segment by misc3d's 3-D Bresenham walk: the axis needing the
    most steps (``|end − start| / delta``) advances by its ``delta`` each step, the others
    whenever their error term turns positive; the walk visits ``floor(steps) + 1`` points,
    starting at the segment's start. Then :func:`points_tetrahedra` with ``size = lwd``.

    Parameters
    ----------
    x, y, z : array_like
        Length-2 vectors ``(start, end)`` for one segment, or ``(K, 2)`` arrays, row ``k`` the
        start and end of segment ``k``.
    delta : float or sequence of up to 3 floats, optional
        Step per axis (recycled to 3). Default: a tenth of the smallest extent of the segments
        per axis, as misc3d's help page says (segments without extent along an axis are left
        out of that axis' minimum).
    lwd : float or sequence of up to 3 floats
        Size of the tetrahedra as a multiple of the points' range per axis.
    color : colour spec or callable
        Colour of the tetrahedra.
    **props
        Passed to :class:`Triangles3D`.

    Returns
    -------
    Triangles3D

    Notes
    -----
    misc3d moves every axis by ``delta[0]`` (its ``ifelse`` returns only the first element), so
    its lines bend whenever the deltas differ. Here each axis moves by its own ``delta``: with
    one ``delta`` for all axes the points are misc3d's, otherwise they follow the segment.

    Examples
    --------
    Two segments, each drawn as a chain of small tetrahedra:

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> y = np.array([[0.0, 0.0], [0.0, 1.0]])
    >>> z = np.array([[0.0, 0.0], [0.0, 1.0]])
    >>> lines = misc3d.lines_tetrahedra(x, y, z, delta=0.1, lwd=0.02, color="blue")
    >>> len(lines) % 4, bool(len(lines) > 8)
    (0, True)
    """
    xs, ys, zs = _segments(x, "x"), _segments(y, "y"), _segments(z, "z")
    for arr, name in ((ys, "y"), (zs, "z")):
        if arr.shape != xs.shape:
            raise ValueError(f"{name}: expected the shape of x {xs.shape}, got {arr.shape}")
    starts = np.ascontiguousarray(np.column_stack([xs[:, 0], ys[:, 0], zs[:, 0]]))
    ends = np.ascontiguousarray(np.column_stack([xs[:, 1], ys[:, 1], zs[:, 1]]))
    d = None if delta is None else _triple(delta, "delta")
    v, f = _native.tetra_lines(starts, ends, _triple(lwd, "lwd"), d)
    _check_props(props, lines_tetrahedra)
    return Triangles3D(v, f, color=color, **props)
