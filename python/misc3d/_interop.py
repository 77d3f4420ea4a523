"""What numpy and xarray users hand in: masked arrays and labelled arrays (matplotlib's
colour maps are recognised in :mod:`misc3d._colors`).

Nothing here imports xarray: objects are recognised by their type's module and attributes, so
it is not needed unless the caller already uses it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "is_dataarray",
    "from_dataarray",
    "split_masked",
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
