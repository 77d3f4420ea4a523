"""The functions that build and move a :class:`~misc3d.Triangles3D`: misc3d's
``makeTriangles``, ``updateTriangles``, ``translateTriangles``, ``scaleTriangles`` and
``transformTriangles`` (the mesh class itself is in :mod:`misc3d._scene`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _misc3d as _native
from ._colors import ColorSpec
from ._scene import Material, MaterialSpec, Triangles3D, _as_faces, _as_vertices, check_properties

__all__ = [
    "Material",
    "Triangles3D",
    "make_triangles",
    "update_triangles",
    "translate_triangles",
    "scale_triangles",
    "transform_triangles",
]


def make_triangles(
    v1: ArrayLike,
    v2: ArrayLike | None = None,
    v3: ArrayLike | None = None,
    color: ColorSpec | Callable[..., Any] = "red",
    color2: ColorSpec | Callable[..., Any] | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorSpec | Callable[..., Any] | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
) -> Triangles3D:
    """Build a :class:`Triangles3D` from any of misc3d's three input forms.

    Parameters
    ----------
    v1, v2, v3 : array_like
        Either three ``(N, 3)`` corner arrays; or ``v1`` a ``(3, V)`` vertex matrix with ``v2``
        a ``(3, N)`` **0-based** index matrix; or ``v1`` alone, a ``(3N, 3)`` array taken in
        threes. Corner forms are welded: exactly equal vertices are merged.
    color, color2, col_mesh : colour spec or callable
        A colour, ``N`` colours, or ``f(x, y, z)`` of the ``(N,)`` triangle midpoints.
    alpha : float or (N,) array_like
        Opacity in [0, 1].
    fill : bool
        ``False`` for a wire frame.
    smooth : int
        Shading level (0 flat, 1 vertex normals, k > 1 subdivided).
    material : str or mapping
        ``"default"``, ``"dull"``, ``"shiny"``, ``"metal"`` or a mapping of constants.

    Returns
    -------
    Triangles3D

    Raises
    ------
    ValueError
        Shapes that fit none of the forms, mismatched lengths, non-finite vertices.

    Examples
    --------
    Three corner arrays (misc3d's ``makeTriangles(v1, v2, v3)``): shared corners are welded.

    >>> import numpy as np
    >>> import misc3d
    >>> v1 = np.array([[0, 0, 0], [1, 1, 0]], float)
    >>> v2 = np.array([[1, 0, 0], [0, 1, 0]], float)
    >>> v3 = np.array([[0, 1, 0], [1, 0, 0]], float)
    >>> sq = misc3d.make_triangles(v1, v2, v3, color="red", color2="green")
    >>> len(sq), len(sq.vertices), sq.area()
    (2, 4, 1.0)

    A ``(3, V)`` vertex matrix with a ``(3, N)`` 0-based index matrix (the teapot's form):

    >>> t = misc3d.datasets.teapot()
    >>> len(misc3d.make_triangles(t.vertices.T, t.faces.T))
    3751
    """
    props: dict[str, Any] = {
        "color": color,
        "color2": color2,
        "alpha": alpha,
        "fill": fill,
        "col_mesh": col_mesh,
        "smooth": smooth,
        "material": material,
    }
    a1 = np.asarray(v1)
    if v2 is not None and v3 is None:
        a2 = np.asarray(v2)
        if a1.ndim != 2 or a1.shape[0] != 3:
            raise ValueError(f"v1: with v2 as indices, v1 must be a (3, V) vertex matrix, got {a1.shape}")
        if a2.ndim != 2 or a2.shape[0] != 3:
            raise ValueError(f"v2: expected a (3, N) 0-based index matrix, got shape {a2.shape}")
        verts = _as_vertices(a1.T, "v1")
        faces = _as_faces(a2.T, len(verts), "v2")
        return Triangles3D(verts, faces, **props)
    if v2 is None and v3 is not None:
        raise ValueError("v2: v3 given without v2; pass all three corner arrays")
    if v2 is None:
        corners = _as_vertices(a1, "v1")
        if len(corners) % 3:
            raise ValueError(f"v1: a triangle soup needs a multiple of 3 rows, got {len(corners)}")
    else:
        cs = [_as_vertices(a, name) for a, name in ((a1, "v1"), (v2, "v2"), (v3, "v3")) if a is not None]
        if not (len(cs[0]) == len(cs[1]) == len(cs[2])):
            raise ValueError(
                f"v2, v3: corner arrays must have the same length, got "
                f"{len(cs[0])}, {len(cs[1])}, {len(cs[2])}"
            )
        corners = np.stack([c.astype(np.float64) for c in cs], axis=1).reshape(-1, 3)
    verts, faces = _native.mesh_weld(np.ascontiguousarray(corners, dtype=np.float64))
    return Triangles3D(verts, faces, **props)


def update_triangles(triangles: Triangles3D, **props: Any) -> Triangles3D:
    """A copy of ``triangles`` with properties replaced.

    Parameters
    ----------
    triangles : Triangles3D
    **props
        Any of ``color, color2, alpha, fill, col_mesh, smooth, material`` (colour callables
        are evaluated at the triangle midpoints).

    Returns
    -------
    Triangles3D
        A new mesh sharing the geometry of ``triangles``.

    Examples
    --------
    >>> import misc3d
    >>> t = misc3d.datasets.teapot()
    >>> shiny = misc3d.update_triangles(t, material="metal", color2=misc3d.heat_colors(len(t)),
    ...                                 smooth=2)
    >>> shiny.material.name, shiny.smooth, shiny.color2.shape
    ('metal', 2, (3751, 4))
    """
    check_properties(props, "update_triangles")
    return _check_tri(triangles).update(**props)


def translate_triangles(
    triangles: Triangles3D, x: float = 0.0, y: float = 0.0, z: float = 0.0
) -> Triangles3D:
    """A copy of ``triangles`` moved by ``(x, y, z)`` (misc3d's ``translateTriangles``).

    Parameters
    ----------
    triangles : Triangles3D
        The mesh to move.
    x, y, z : float
        The amounts added to each coordinate.

    Returns
    -------
    Triangles3D
        The moved mesh, with the properties of ``triangles``.

    Examples
    --------
    >>> import misc3d
    >>> t = misc3d.datasets.teapot()
    >>> moved = misc3d.translate_triangles(t, 1.0, 0.0, -2.0)
    >>> (moved.vertices - t.vertices).max(axis=0).round(12).tolist()
    [1.0, 0.0, -2.0]
    """
    return _check_tri(triangles).translate(x, y, z)


def scale_triangles(
    triangles: Triangles3D, x: float = 1.0, y: float | None = None, z: float | None = None
) -> Triangles3D:
    """A copy of ``triangles`` scaled by ``(x, y, z)`` (misc3d's ``scaleTriangles``).

    Parameters
    ----------
    triangles : Triangles3D
        The mesh to scale (about the origin).
    x : float
        The factor of the x coordinates.
    y, z : float, optional
        The factors of the y and z coordinates; they default to ``x``.

    Returns
    -------
    Triangles3D
        The scaled mesh, with the properties of ``triangles``.

    Examples
    --------
    >>> import misc3d
    >>> t = misc3d.datasets.teapot()
    >>> half = misc3d.scale_triangles(t, 0.5)
    >>> round(half.area() / t.area(), 12)
    0.25
    """
    return _check_tri(triangles).scale(x, y, z)


def transform_triangles(triangles: Triangles3D, R: ArrayLike) -> Triangles3D:  # noqa: N803
    """A copy of ``triangles`` with vertices mapped by the 4×4 homogeneous matrix ``R``.

    Each vertex ``(x, y, z)`` becomes ``(R @ (x, y, z, 1))[:3] / w`` as in misc3d.

    Parameters
    ----------
    triangles : Triangles3D
        The mesh to transform.
    R : (4, 4) array_like of float
        The homogeneous transformation matrix.

    Returns
    -------
    Triangles3D
        The transformed mesh, with the properties of ``triangles``.

    Examples
    --------
    A quarter turn about the z axis:

    >>> import numpy as np
    >>> import misc3d
    >>> R = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float)
    >>> t = misc3d.datasets.teapot()
    >>> turned = misc3d.transform_triangles(t, R)
    >>> np.allclose(turned.vertices[:, 0], -t.vertices[:, 1])
    True
    """
    return _check_tri(triangles).transform(R)


def _check_tri(t: object) -> Triangles3D:
    if not isinstance(t, Triangles3D):
        raise TypeError(f"triangles: expected a Triangles3D, got {type(t).__name__}")
    return t
