"""Mesh builders: surface_triangles, parametric3d, points/lines tetrahedra, kde3d (in progress)."""

from __future__ import annotations

from typing import Any


def surface_triangles(x: Any, y: Any, f: Any, **kwargs: Any) -> Any:
    """Mesh of z = f(x, y) over a rectangular grid."""
    raise NotImplementedError


def parametric3d(fx: Any, fy: Any, fz: Any, **kwargs: Any) -> Any:
    """Two-parameter surface."""
    raise NotImplementedError


def points_tetrahedra(x: Any, y: Any, z: Any, **kwargs: Any) -> Any:
    """Small tetrahedra at points."""
    raise NotImplementedError


def lines_tetrahedra(x: Any, y: Any, z: Any, **kwargs: Any) -> Any:
    """Small tetrahedra along line segments."""
    raise NotImplementedError


def kde3d(x: Any, y: Any, z: Any, h: Any = None, n: Any = 20, lims: Any = None) -> Any:
    """3D Gaussian kernel density estimate on a grid."""
    raise NotImplementedError
