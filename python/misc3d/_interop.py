"""What numpy, xarray and matplotlib users hand in: masked arrays, labelled arrays, colormaps.

Nothing here imports xarray or matplotlib: objects are recognised by their type's module and
attributes, so neither is needed unless the caller already uses it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "is_dataarray",
    "from_dataarray",
    "split_masked",
    "colormap",
    "colormap_colors",
]


def is_dataarray(obj: object) -> bool:
    """Whether ``obj`` is an ``xarray.DataArray`` (without importing xarray)."""
    t = type(obj)
    return t.__name__ == "DataArray" and t.__module__.split(".")[0] == "xarray"


def from_dataarray(
    da: Any,
    x: ArrayLike | None,
    y: ArrayLike | None,
    z: ArrayLike | None,
    arg: str = "f",
) -> tuple[NDArray[Any], ArrayLike | None, ArrayLike | None, ArrayLike | None]:
    """The values of a 3-D ``xarray.DataArray`` and its coordinates as ``x, y, z``, in the
    order of its dimensions, unless given. A dimension with a strictly decreasing coordinate
    (latitudes from north to south) is flipped so that the grid increases; a dimension without
    a coordinate gets ``0..n-1``.

    Raises
    ------
    ValueError
        For a DataArray that is not 3-D.
    """
    if da.ndim != 3:
        raise ValueError(f"{arg}: expected a 3-D DataArray, got dimensions {tuple(da.dims)}")
    vals = np.asarray(da.values)
    grids: list[ArrayLike | None] = [x, y, z]
    for axis, dim in enumerate(da.dims):
        if grids[axis] is not None or dim not in da.coords:
            continue
        c = np.asarray(da.coords[dim].values)
        if c.ndim != 1 or c.dtype.kind not in "biuf":
            continue  # e.g. datetimes: the index grid
        if len(c) > 1 and np.all(np.diff(c) < 0):
            vals = np.flip(vals, axis=axis)
            c = c[::-1]
        grids[axis] = c
    return vals, grids[0], grids[1], grids[2]


def split_masked(a: Any) -> tuple[Any, NDArray[np.bool_] | None]:
    """``(data, valid)`` for a ``numpy.ma.MaskedArray`` (``valid`` is ``True`` where the
    array is not masked), ``(a, None)`` for anything else."""
    if isinstance(a, np.ma.MaskedArray):
        m = np.ma.getmaskarray(a)
        return np.ma.getdata(a), (~m if m.any() else None)
    return a, None


#: misc3d's palette functions that ``color`` also takes as colour maps (filled in lazily).
_PALETTES: tuple[Callable[..., Any], ...] = ()


def _palettes() -> tuple[Callable[..., Any], ...]:
    global _PALETTES
    if not _PALETTES:
        from . import _colors as c

        _PALETTES = (
            c.heat_colors,
            c.terrain_colors,
            c.topo_colors,
            c.rainbow,
            c.cm_colors,
            c.gray_colors,
        )
    return _PALETTES


def colormap(spec: object) -> Callable[[NDArray[np.float64]], NDArray[np.float64]] | None:
    """A function from values in [0, 1] to ``(n, 4)`` RGBA, where ``spec`` is a colour map:
    a matplotlib ``Colormap``, the name of one that is not also a colour name (``"viridis"``;
    ``"gray"`` and ``"pink"`` stay colours), or one of misc3d's palette functions
    (``heat_colors``, ...; 256 of their colours). ``None`` for anything else."""
    t = type(spec)
    if t.__module__.split(".")[0] == "matplotlib" and hasattr(spec, "N") and callable(spec):
        cm = spec

        def mpl(v: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.asarray(cm(v), dtype=np.float64).reshape(-1, 4)

        return mpl
    if isinstance(spec, str):
        from . import _misc3d as _native

        try:
            _native.parse_colors([spec], "color")
            return None
        except ValueError:
            pass
        try:
            import matplotlib
        except ImportError:
            return None
        try:
            named = matplotlib.colormaps[spec]
        except KeyError:
            return None
        return colormap(named)
    inner = getattr(spec, "__wrapped__", spec)  # misc3d.heat_colors is a keyword-checking wrapper
    if callable(spec) and any(inner is p for p in _palettes()):
        from ._colors import to_rgba

        table = to_rgba(spec(256))

        def pal(v: NDArray[np.float64]) -> NDArray[np.float64]:
            i = np.clip(np.floor(np.asarray(v) * 256), 0, 255).astype(np.intp)
            return np.ascontiguousarray(table[i])

        return pal
    return None


def colormap_colors(
    cmap: Callable[[NDArray[np.float64]], NDArray[np.float64]], values: ArrayLike
) -> NDArray[np.float64]:
    """``cmap`` at ``values`` normalised to [0, 1] over their finite range (all 0.5 where the
    range is empty), as matplotlib's default ``Normalize`` does."""
    v = np.asarray(values, dtype=np.float64).ravel()
    fin = np.isfinite(v)
    if not fin.any():
        return cmap(np.full(len(v), 0.5))
    lo, hi = float(v[fin].min()), float(v[fin].max())
    t = np.full(len(v), 0.5) if hi <= lo else (v - lo) / (hi - lo)
    return cmap(np.clip(np.where(fin, t, 0.5), 0.0, 1.0))
