"""Isosurfaces: contour3d and compute_contour3d (in progress: issue 3)."""

from __future__ import annotations

from typing import Any


def contour3d(f: Any, level: Any, *args: Any, **kwargs: Any) -> Any:
    """Isosurfaces of a function or 3D array (marching cubes 33)."""
    raise NotImplementedError("contour3d: in progress")


def compute_contour3d(vol: Any, maxvol: Any = None, level: Any = None, *args: Any, **kwargs: Any) -> Any:
    """The raw triangles of one level."""
    raise NotImplementedError("compute_contour3d: in progress")
