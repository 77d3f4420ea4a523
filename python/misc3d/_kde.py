"""``kde3d``: misc3d's 3-D Gaussian kernel density estimate on a regular grid."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._progress import progress_enabled, reporting

__all__ = ["kde3d", "bandwidth_nrd"]


def _data(a: ArrayLike, arg: str) -> NDArray[np.float64]:
    arr = np.asarray(a)
    if arr.dtype.kind not in "fiub":
        raise TypeError(f"{arg}: expected numeric data, got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{arg}: expected a 1-D array of coordinates, got shape {arr.shape}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def _recycle(a: Any, arg: str, length: int = 3) -> list[Any]:
    vals = np.atleast_1d(np.asarray(a)).ravel()
    if not 1 <= len(vals) <= length:
        raise ValueError(
            f"{arg}: expected 1 to {length} values (recycled to {length}), got {len(vals)}"
        )
    return [vals[i % len(vals)] for i in range(length)]


def _grid_sizes(n: Any) -> tuple[int, int, int]:
    out = []
    for k in _recycle(n, "n"):
        if isinstance(k, (bool, np.bool_)) or not np.issubdtype(np.asarray(k).dtype, np.number):
            raise TypeError(f"n: expected integer grid sizes, got {n!r}")
        kf = float(k)
        if not np.isfinite(kf) or kf != round(kf):
            raise ValueError(f"n: grid sizes must be whole numbers, got {n!r}")
        if kf < 2:
            raise ValueError(f"n: grid sizes must be >= 2, got {n!r}")
        out.append(int(kf))
    return (out[0], out[1], out[2])


def _floats(a: Any, arg: str, length: int) -> list[float]:
    try:
        return [float(v) for v in _recycle(a, arg, length)]
    except (TypeError, ValueError) as e:
        if str(e).startswith(arg):
            raise
        raise TypeError(f"{arg}: expected numbers, got {a!r}") from None


def kde3d(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    h: float | ArrayLike | None = None,
    n: int | ArrayLike = 20,
    lims: ArrayLike | None = None,
    progress: bool | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Three-dimensional Gaussian kernel density estimate on a regular grid (misc3d's ``kde3d``).

    ``d[i, j, k] = (1/N) Σ_l φ(gx[i]; x[l], h[0]) φ(gy[j]; y[l], h[1]) φ(gz[k]; z[l], h[2])``
    with ``φ(·; m, s)`` the normal density of mean ``m`` and standard deviation ``s``. Computed
    in Rust as a separable product, in parallel, without the GIL.

    Parameters
    ----------
    x, y, z : (N,) array_like
        Coordinates of the data points (finite, equal lengths).
    h : float or sequence of up to 3 floats, optional
        Bandwidths (kernel standard deviations) per axis, recycled to 3. Default: misc3d's,
        ``MASS::bandwidth.nrd(.) / 6`` per axis (``misc3d._kde.bandwidth_nrd``).
    n : int or sequence of up to 3 ints
        Grid points per axis (each >= 2), recycled to 3.
    lims : sequence of 2 or 6 floats, optional
        ``(xlo, xhi, ylo, yhi, zlo, zhi)``, or one ``(lo, hi)`` pair for all axes. Default: the
        data ranges.
    progress : bool, optional
        Show a progress bar for an estimate that takes longer than 2 s (``None``: in
        interactive sessions). Ctrl-C stops large estimates in any case.

    Returns
    -------
    gx, gy, gz : ndarray
        The grid along each axis (R's ``seq(lo, hi, length = n)``).
    d : (n[0], n[1], n[2]) ndarray
        The density at the grid points (axis 0 ↔ x).

    Raises
    ------
    ValueError
        Mismatched lengths or non-finite data (naming ``x``, ``y`` or ``z``), ``n < 2``,
        non-positive ``h``, bad ``lims``, or a default bandwidth of zero (data without spread).

    Examples
    --------
    >>> import misc3d
    >>> q = misc3d.datasets.quakes()
    >>> gx, gy, gz, d = misc3d.kde3d(q["long"], q["lat"], -q["depth"], n=40)
    >>> d.shape, gx.shape
    ((40, 40, 40), (40,))
    """
    xs, ys, zs = _data(x, "x"), _data(y, "y"), _data(z, "z")
    for arr, name in ((ys, "y"), (zs, "z")):
        if len(arr) != len(xs):
            raise ValueError(
                f"{name}: data vectors must have the same length: x has {len(xs)}, "
                f"{name} has {len(arr)}"
            )
    nn = _grid_sizes(n)
    hh = None if h is None else _floats(h, "h", 3)
    ll = None
    if lims is not None:
        try:
            lv = np.atleast_1d(np.asarray(lims, dtype=np.float64)).ravel()
        except (TypeError, ValueError):
            raise TypeError(f"lims: expected 2 or 6 numbers, got {lims!r}") from None
        if len(lv) == 2:
            lv = np.tile(lv, 3)
        elif len(lv) != 6:
            raise ValueError(f"lims: expected 2 or 6 limits, got {len(lv)}")
        ll = [float(v) for v in lv]

    with reporting(progress_enabled(progress)):
        gx, gy, gz, d, used = _native.kde3d_grid(xs, ys, zs, nn, hh, ll)
    if not np.isfinite(d).all():
        # (found by the Hypothesis suite: data whose interquartile range is 1e-274 give a
        # bandwidth whose kernel overflows: inf and NaN densities)
        raise ValueError(
            f"h: the bandwidths {[float(t) for t in np.atleast_1d(used)]} are too small for a "
            "finite density (the data barely spread along some axis); pass a larger h"
        )
    return gx, gy, gz, d


def bandwidth_nrd(x: ArrayLike) -> float:
    """MASS's normal-reference bandwidth ``4 · 1.06 · min(sd, IQR/1.34) · N^(-1/5)``.

    ``sd`` uses the divisor ``N − 1`` and the IQR R's default quantiles (type 7). misc3d's
    :func:`kde3d` uses a sixth of it.
    """
    return float(_native.kde_bandwidth_nrd(_data(x, "x")))
