"""The data sets misc3d's examples use, shipped inside the package.

``teapot``: misc3d's Utah teapot (1976 vertices, 3751 triangles), converted by misc3d's authors
from a netCDF file by Dave Forrest. ``volcano``: R's ``datasets::volcano``, Maunga Whau (Mt
Eden, Auckland) on a 10 m grid, digitised by Ross Ihaka. ``quakes``: R's ``datasets::quakes``,
1000 earthquakes off Fiji since 1964.
"""

from __future__ import annotations

import functools
from importlib import resources

import numpy as np
from numpy.typing import NDArray

from ._scene import Triangles3D

__all__ = ["teapot", "volcano", "quakes"]


def _load(name: str, skip: int, dtype: type = np.float64) -> NDArray[np.float64]:
    with resources.files("misc3d").joinpath("data", name).open("r") as fh:
        return np.loadtxt(fh, delimiter=",", skiprows=skip, dtype=dtype)


@functools.cache
def _teapot_arrays() -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    v = _load("teapot_vertices.csv", 0)
    f = _load("teapot_triangles.csv", 0, np.int64).astype(np.int32)
    v.setflags(write=False)
    f.setflags(write=False)
    return v, f


def teapot(color: str = "red", color2: str | None = None) -> Triangles3D:
    """misc3d's Utah teapot as a :class:`~misc3d.Triangles3D` (1976 vertices, 3751 triangles).

    Parameters
    ----------
    color, color2 : colour spec
        Front and back colours (misc3d's examples use ``"red"`` and ``"green"``).

    Returns
    -------
    Triangles3D
        The open mesh (307 boundary edges, 3 components), consistently wound.

    Examples
    --------
    >>> import misc3d
    >>> ttri = misc3d.datasets.teapot(color="red", color2="green")
    >>> len(ttri), len(ttri.vertices), ttri.edge_census()["boundary"]
    (3751, 1976, 307)
    """
    v, f = _teapot_arrays()
    return Triangles3D(v, f, color=color, color2=color2)


def volcano() -> NDArray[np.float64]:
    """R's ``volcano`` height matrix, shape ``(87, 61)``, metres (row i = x index).

    Returns
    -------
    (87, 61) ndarray of float64
        Heights in metres of Maunga Whau on a 10 m grid.

    Examples
    --------
    >>> import misc3d
    >>> z = misc3d.datasets.volcano()
    >>> z.shape, float(z.max())
    ((87, 61), 195.0)
    """
    v = _load("volcano.csv", 0)
    if v.shape != (87, 61):
        # The CSV may carry a header row.
        v = _load("volcano.csv", 1)
    return v


def quakes() -> dict[str, NDArray[np.float64]]:
    """R's ``quakes``: a dict of 1-D arrays ``lat, long, depth, mag`` (1000 events).

    Returns
    -------
    dict of str to (1000,) ndarray of float64
        ``lat`` and ``long`` in degrees, ``depth`` in km, ``mag`` on the Richter scale: the
        events near Fiji since 1964.

    Examples
    --------
    >>> import misc3d
    >>> q = misc3d.datasets.quakes()
    >>> sorted(q), len(q["depth"])
    (['depth', 'lat', 'long', 'mag'], 1000)
    """
    a = _load("quakes.csv", 1)
    return {"lat": a[:, 0], "long": a[:, 1], "depth": a[:, 2], "mag": a[:, 3]}
