"""The ``Triangles3D`` mesh and the functions that build and move it."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._colors import ColorSpec, resolve_colors

if TYPE_CHECKING:
    import meshio
    import pyvista
    import trimesh

__all__ = [
    "Material",
    "Triangles3D",
    "make_triangles",
    "update_triangles",
    "translate_triangles",
    "scale_triangles",
    "transform_triangles",
    "is_scene",
    "scene_list",
]


@dataclasses.dataclass(frozen=True)
class Material:
    """Phong material constants, as in misc3d's ``materials.database``.

    Parameters
    ----------
    ambient, diffuse, specular : float
        Reflection coefficients.
    exponent : float
        Specular exponent.
    sr : float
        Mix of the specular colour between white (0) and the surface colour (1).
    name : str
        The material's name (``"custom"`` for a mapping).

    Examples
    --------
    >>> import misc3d
    >>> misc3d.datasets.teapot().update(material="metal").material.as_tuple()
    (0.45, 0.45, 1.5, 25.0, 0.5)
    >>> misc3d.Material(ambient=0.2, diffuse=0.6, specular=0.8, exponent=30.0).name
    'default'
    """

    ambient: float = 0.3
    diffuse: float = 0.7
    specular: float = 0.1
    exponent: float = 10.0
    sr: float = 0.0
    name: str = "default"

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        """The five constants ``(ambient, diffuse, specular, exponent, sr)``."""
        return (self.ambient, self.diffuse, self.specular, self.exponent, self.sr)


MATERIALS: dict[str, Material] = {
    "default": Material(0.3, 0.7, 0.1, 10.0, 0.0, "default"),
    "dull": Material(0.3, 0.8, 0.0, 10.0, 0.0, "dull"),
    "shiny": Material(0.36, 0.72, 1.08, 20.0, 0.0, "shiny"),
    "metal": Material(0.45, 0.45, 1.5, 25.0, 0.5, "metal"),
}

MaterialSpec = Union[str, Material, Mapping[str, float]]

#: The rendering properties every Triangles3D carries.
_PROPERTIES = frozenset({"color", "color2", "alpha", "fill", "col_mesh", "smooth", "material"})


def resolve_material(material: MaterialSpec, arg: str = "material") -> Material:
    """Turns a material name, mapping or :class:`Material` into a :class:`Material`.

    Raises
    ------
    ValueError
        For an unknown name or a mapping with unknown or missing keys.
    """
    if isinstance(material, Material):
        return material
    if isinstance(material, str):
        try:
            return MATERIALS[material]
        except KeyError:
            raise ValueError(
                f"{arg}: unknown material {material!r}; expected one of "
                f"{sorted(MATERIALS)} or a mapping with ambient, diffuse, specular, exponent, sr"
            ) from None
    if isinstance(material, Mapping):
        keys = {"ambient", "diffuse", "specular", "exponent", "sr"}
        unknown = set(material) - keys
        if unknown:
            raise ValueError(f"{arg}: unknown material keys {sorted(unknown)}; allowed {sorted(keys)}")
        base = MATERIALS["default"]
        vals = {k: float(material.get(k, getattr(base, k))) for k in keys}
        for k, x in vals.items():
            if not np.isfinite(x) or x < 0:
                raise ValueError(f"{arg}: {k} must be a finite number >= 0, got {x}")
        return Material(name="custom", **vals)
    raise TypeError(
        f"{arg}: expected a material name, a mapping or a Material, got {type(material).__name__}"
    )


def _as_vertices(a: ArrayLike, arg: str) -> NDArray[np.floating[Any]]:
    arr = np.asarray(a)
    if arr.dtype.kind not in "fiub":
        raise TypeError(f"{arg}: expected a numeric array, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{arg}: expected an (n, 3) array, got shape {arr.shape}")
    if arr.dtype != np.float32:
        arr = arr.astype(np.float64, copy=False)
    arr = np.ascontiguousarray(arr)
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        raise ValueError(f"{arg}: vertices must be finite; row {bad} is {arr[bad].tolist()}")
    return arr


def _as_faces(a: ArrayLike, n_vertices: int, arg: str) -> NDArray[np.int32]:
    arr = np.asarray(a)
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise ValueError(f"{arg}: face indices must be whole numbers")
    elif arr.dtype.kind not in "iu":
        raise TypeError(f"{arg}: expected an integer index array, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{arg}: expected an (n, 3) index array, got shape {arr.shape}")
    if arr.size and (arr.min() < 0 or arr.max() >= n_vertices):
        raise ValueError(
            f"{arg}: indices must lie in [0, {n_vertices - 1}] (0-based), "
            f"got range [{arr.min()}, {arr.max()}]"
        )
    return np.ascontiguousarray(arr, dtype=np.int32)


def _per_triangle(values: NDArray[Any], n: int, arg: str) -> NDArray[Any]:
    if len(values) not in (1, n):
        raise ValueError(f"{arg}: expected 1 or {n} values (one per triangle), got {len(values)}")
    return values


def _needs_midpoints(spec: object) -> bool:
    if callable(spec):
        return True
    if isinstance(spec, str):
        from ._interop import colormap

        return colormap(spec) is not None
    return False


class Triangles3D:
    """A triangle mesh with rendering properties: misc3d's ``Triangles3D``.

    Geometry is indexed: ``vertices`` ``(V, 3)`` (float64; float32 for isosurfaces from
    :func:`contour3d`), ``faces`` ``(N, 3)`` int32 of 0-based indices, ``normals`` ``(V, 3)``
    per-vertex unit normals. ``v1, v2, v3`` (misc3d's corner matrices) are gathered on access.

    Properties: ``color`` ``(1, 4)`` or ``(N, 4)`` float RGBA, ``color2`` (back faces; ``None`` =
    same as ``color``), ``alpha`` ``(1,)`` or ``(N,)``, ``fill``, ``col_mesh`` (wire colour,
    ``None`` = none for filled meshes), ``smooth`` (int >= 0) and ``material``.

    Use :func:`make_triangles` to build one from misc3d's three input forms. Meshes are
    immutable in practice: ``update``, ``translate``, ``scale`` and ``transform`` return new
    meshes that share unchanged arrays.

    Parameters
    ----------
    vertices : (V, 3) array_like of float
        The vertex positions (finite).
    faces : (N, 3) array_like of int
        0-based vertex indices of each triangle, in misc3d's winding.
    normals : (V, 3) array_like of float, optional
        Per-vertex normals; computed from the faces when needed if omitted.
    color, color2, col_mesh : colour spec or callable
        A colour, ``N`` colours, or ``f(x, y, z)`` of the ``(N,)`` triangle midpoints.
    alpha : float or (N,) array_like
        Opacity in [0, 1].
    fill : bool
        ``False`` for a wire frame.
    smooth : int
        Shading level (0 flat, 1 vertex normals, k > 1 subdivided).
    material : str, Material or mapping
        ``"default"``, ``"dull"``, ``"shiny"``, ``"metal"`` or a mapping of constants.

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> tet = misc3d.Triangles3D(v, f, color="steelblue")
    >>> len(tet), tet.edge_census()["boundary"]
    (4, 0)
    >>> round(abs(tet.signed_volume()), 6)
    0.166667
    """

    __slots__ = (
        "_vertices",
        "_faces",
        "_normals",
        "_color",
        "_color2",
        "_alpha",
        "_fill",
        "_col_mesh",
        "_smooth",
        "_material",
    )

    def __init__(
        self,
        vertices: ArrayLike,
        faces: ArrayLike,
        normals: ArrayLike | None = None,
        color: ColorSpec | Callable[..., Any] = "red",
        color2: ColorSpec | Callable[..., Any] | None = None,
        alpha: float | ArrayLike = 1.0,
        fill: bool = True,
        col_mesh: ColorSpec | Callable[..., Any] | None = None,
        smooth: int = 0,
        material: MaterialSpec = "default",
    ) -> None:
        v = _as_vertices(vertices, "vertices")
        f = _as_faces(faces, len(v), "faces")
        v.setflags(write=False)
        f.setflags(write=False)
        self._vertices = v
        self._faces = f
        if normals is not None:
            nrm = np.ascontiguousarray(normals)
            if nrm.shape != v.shape:
                raise ValueError(f"normals: expected shape {v.shape}, got {nrm.shape}")
            nrm.setflags(write=False)
            self._normals: NDArray[Any] | None = nrm
        else:
            self._normals = None
        self._set_props(
            color=color,
            color2=color2,
            alpha=alpha,
            fill=fill,
            col_mesh=col_mesh,
            smooth=smooth,
            material=material,
        )

    @classmethod
    def _trusted(
        cls,
        vertices: NDArray[Any],
        faces: NDArray[np.int32],
        normals: NDArray[Any] | None,
        **props: Any,
    ) -> Triangles3D:
        """Builds a mesh from native output that is valid by construction (C-contiguous
        ``(V, 3)`` finite vertices, in-range int32 faces): skips the validation passes, which
        matter for isosurfaces of millions of triangles. Not for user input. ``props`` must give
        every property (``color, color2, alpha, fill, col_mesh, smooth, material``)."""
        missing = _PROPERTIES - set(props)
        if missing:
            raise TypeError(f"_trusted: missing properties {sorted(missing)}")
        t = object.__new__(cls)
        for a in (vertices, faces, normals):
            if a is not None:
                a.setflags(write=False)
        t._vertices = vertices
        t._faces = faces
        t._normals = normals
        t._set_props(**props)
        return t

    # -- properties ---------------------------------------------------------------------------

    def _set_props(self, **props: Any) -> None:
        n = len(self._faces)
        need_mid = any(_needs_midpoints(props.get(k)) for k in ("color", "color2", "col_mesh"))
        mid = self.midpoints() if need_mid else None
        if "color" in props:
            self._color = _per_triangle(resolve_colors(props["color"], n, "color", mid), n, "color")
        if "color2" in props:
            c2 = props["color2"]
            self._color2 = (
                None if c2 is None else _per_triangle(resolve_colors(c2, n, "color2", mid), n, "color2")
            )
        if "alpha" in props:
            a = np.atleast_1d(np.asarray(props["alpha"], dtype=np.float64))
            if a.ndim != 1:
                raise ValueError(f"alpha: expected a number or a 1-D array, got shape {a.shape}")
            if not np.all((a >= 0) & (a <= 1)):
                raise ValueError("alpha: values must lie in [0, 1]")
            self._alpha = _per_triangle(a, n, "alpha")
        if "fill" in props:
            fill = props["fill"]
            if not isinstance(fill, (bool, np.bool_)):
                raise TypeError(f"fill: expected True or False, got {fill!r}")
            self._fill = bool(fill)
        if "col_mesh" in props:
            cm = props["col_mesh"]
            self._col_mesh = (
                None
                if cm is None
                else _per_triangle(resolve_colors(cm, n, "col_mesh", mid), n, "col_mesh")
            )
        if "smooth" in props:
            s = props["smooth"]
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                raise ValueError(f"smooth: expected an integer >= 0, got {s!r}")
            self._smooth = int(s)
        if "material" in props:
            self._material = resolve_material(props["material"])
        for a_ in (self._color, self._alpha):
            a_.setflags(write=False)

    @property
    def vertices(self) -> NDArray[np.floating[Any]]:
        """``(V, 3)`` vertex coordinates (read-only)."""
        return self._vertices

    @property
    def faces(self) -> NDArray[np.int32]:
        """``(N, 3)`` int32 0-based vertex indices (read-only)."""
        return self._faces

    @property
    def normals(self) -> NDArray[np.floating[Any]]:
        """``(V, 3)`` unit vertex normals: the field's gradient for isosurfaces, otherwise the
        area-weighted mean of the face normals (computed once, on first access)."""
        if self._normals is None:
            n = _native.mesh_vertex_normals(self._vertices64(), self._faces)
            n.setflags(write=False)
            self._normals = n
        return self._normals

    @property
    def face_normals(self) -> NDArray[np.float64]:
        """``(N, 3)`` unit face normals ``(v2 - v1) × (v3 - v2)`` (misc3d's orientation)."""
        return _native.mesh_face_normals(self._vertices64(), self._faces)

    def _vertices64(self) -> NDArray[np.float64]:
        return np.ascontiguousarray(self._vertices, dtype=np.float64)

    def _corners(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return _native.mesh_gather(self._vertices64(), self._faces)  # type: ignore[no-any-return]

    @property
    def v1(self) -> NDArray[np.float64]:
        """``(N, 3)`` first corners (gathered on each access)."""
        return self._corners()[0]

    @property
    def v2(self) -> NDArray[np.float64]:
        """``(N, 3)`` second corners (gathered on each access)."""
        return self._corners()[1]

    @property
    def v3(self) -> NDArray[np.float64]:
        """``(N, 3)`` third corners (gathered on each access)."""
        return self._corners()[2]

    @property
    def color(self) -> NDArray[np.float64]:
        """``(1, 4)`` or ``(N, 4)`` RGBA front colours in [0, 1]."""
        return self._color

    @property
    def color2(self) -> NDArray[np.float64] | None:
        """Back-face colours like :attr:`color`, or ``None`` (same as the front)."""
        return self._color2

    @property
    def alpha(self) -> NDArray[np.float64]:
        """``(1,)`` or ``(N,)`` opacities in [0, 1]."""
        return self._alpha

    @property
    def fill(self) -> bool:
        """``False`` draws a wire frame in :attr:`col_mesh`."""
        return self._fill

    @property
    def col_mesh(self) -> NDArray[np.float64] | None:
        """Wire colours, or ``None``: filled meshes draw no lines, wire frames use :attr:`color`."""
        return self._col_mesh

    @property
    def smooth(self) -> int:
        """Shading level: 0 flat, 1 averaged vertex normals, k > 1 subdivided 4**(k-1) times."""
        return self._smooth

    @property
    def material(self) -> Material:
        """The :class:`Material` constants."""
        return self._material

    def __len__(self) -> int:
        return len(self._faces)

    def __repr__(self) -> str:
        return (
            f"Triangles3D({len(self)} triangles, {len(self._vertices)} vertices, "
            f"material={self._material.name!r}, fill={self._fill}, smooth={self._smooth})"
        )

    # -- measures -----------------------------------------------------------------------------

    def midpoints(self) -> NDArray[np.float64]:
        """``(N, 3)`` triangle centroids ``(v1 + v2 + v3) / 3``."""
        v = self._vertices64()
        return v[self._faces].mean(axis=1) if len(self._faces) else np.zeros((0, 3))

    def area(self) -> float:
        """Total surface area."""
        return float(_native.mesh_area(self._vertices64(), self._faces))

    def signed_volume(self) -> float:
        """Enclosed volume ``Σ v1 · (v2 × v3) / 6``; negative when normals point inwards."""
        return float(_native.mesh_signed_volume(self._vertices64(), self._faces))

    def edge_census(self) -> dict[str, int]:
        """Edge counts by use (``boundary``, ``manifold``, ``nonmanifold``), ``inconsistent``
        windings, ``duplicate_faces`` and the Euler characteristic ``euler`` (degenerate
        triangles excluded)."""
        return dict(_native.mesh_census(self._faces))

    def bounds(self) -> NDArray[np.float64]:
        """``(2, 3)`` array of the minimum and maximum coordinates."""
        if len(self._vertices) == 0:
            return np.full((2, 3), np.nan)
        return np.stack([self._vertices.min(axis=0), self._vertices.max(axis=0)]).astype(np.float64)

    # -- derived meshes -----------------------------------------------------------------------

    def _props(self) -> dict[str, Any]:
        return {
            "color": self._color,
            "color2": self._color2,
            "alpha": self._alpha,
            "fill": self._fill,
            "col_mesh": self._col_mesh,
            "smooth": self._smooth,
            "material": self._material,
        }

    def _with(
        self,
        vertices: NDArray[Any] | None = None,
        normals: NDArray[Any] | None | bool = False,
        **props: Any,
    ) -> Triangles3D:
        """A copy sharing arrays, with new geometry (``normals=False`` keeps the old ones)."""
        new = object.__new__(Triangles3D)
        new._vertices = self._vertices if vertices is None else vertices
        if vertices is not None:
            new._vertices.setflags(write=False)
        new._faces = self._faces
        new._normals = self._normals if normals is False else normals  # type: ignore[assignment]
        for k, val in self._props().items():
            setattr(new, "_" + k, val)
        if props:
            new._set_props(**props)
        return new

    def update(self, **props: Any) -> Triangles3D:
        """A copy with some properties replaced (see :func:`update_triangles`)."""
        _check_properties(props, "Triangles3D.update")
        return self._with(**props)

    def transform(self, matrix: ArrayLike) -> Triangles3D:
        """Applies a 4×4 homogeneous matrix to the vertices (column vectors, divided by w)."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4):
            raise ValueError(f"matrix: expected a 4x4 homogeneous matrix, got shape {m.shape}")
        if not np.isfinite(m).all():
            raise ValueError("matrix: entries must be finite")
        v = _native.mesh_transform(self._vertices64(), np.ascontiguousarray(m))
        if not np.isfinite(v).all():
            raise ValueError("matrix: the transform sends some vertices to infinity (w = 0)")
        return self._with(vertices=v, normals=None)

    def translate(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Triangles3D:
        """Moves the mesh by ``(x, y, z)``."""
        m = np.eye(4)
        m[:3, 3] = [x, y, z]
        return self.transform(m)

    def scale(self, x: float = 1.0, y: float | None = None, z: float | None = None) -> Triangles3D:
        """Scales the coordinates; ``y`` and ``z`` default to ``x``."""
        y = x if y is None else y
        z = x if z is None else z
        return self.transform(np.diag([x, y, z, 1.0]))

    def export(
        self, path: str, format: str | None = None, orientation: str | None = None
    ) -> str:
        """Writes the mesh to a file; see :func:`misc3d.export_scene`."""
        from ._export import export_scene

        return export_scene(self, path, format=format, orientation=orientation)

    # -- other packages -----------------------------------------------------------------------

    def oriented(self, orientation: str = "outward") -> Triangles3D:
        """The mesh wound ``"outward"`` (a closed mesh then encloses a positive signed volume),
        ``"inward"``, or as it is (``"keep"``). A mesh turned over swaps ``color`` and
        ``color2`` and negates its normals, so it draws the same picture."""
        from ._convert import orient

        return orient(self, orientation)

    def to_trimesh(self, orientation: str = "outward") -> trimesh.Trimesh:
        """A ``trimesh.Trimesh``: vertices, faces, vertex normals and per-face RGBA colours
        (the outside's, alpha folded in). ``orientation`` as in :meth:`oriented`; the default
        ``"outward"`` gives a positive ``volume`` for a closed mesh. Needs ``trimesh``."""
        from ._convert import to_trimesh

        return to_trimesh(self, orientation)

    def to_pyvista(self, orientation: str = "outward") -> pyvista.PolyData:
        """A ``pyvista.PolyData``: points, triangles, point data ``"Normals"`` and uint8 cell
        data ``"RGBA"`` (the active scalars; ``mesh.plot(rgba=True)``). Needs ``pyvista``."""
        from ._convert import to_pyvista

        return to_pyvista(self, orientation)

    def to_meshio(self, orientation: str = "outward") -> meshio.Mesh:
        """A ``meshio.Mesh``: points, a ``"triangle"`` block, point data ``"Normals"`` and
        float cell data ``"RGBA"`` in [0, 1]. Needs ``meshio``."""
        from ._convert import to_meshio

        return to_meshio(self, orientation)

    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh, **props: Any) -> Triangles3D:
        """A mesh from a ``trimesh.Trimesh``: vertices, faces, and its face (or vertex)
        colours as ``color``; the winding is kept. ``props`` (``color``, ``material``, ...)
        win over the colours."""
        from ._convert import from_trimesh

        _check_properties(props, "Triangles3D.from_trimesh")
        return from_trimesh(mesh, **props)

    @classmethod
    def from_pyvista(cls, mesh: pyvista.PolyData, **props: Any) -> Triangles3D:
        """A mesh from a ``pyvista.PolyData`` (triangulated where needed), with RGB(A) cell
        or point data as ``color``; the winding is kept."""
        from ._convert import from_pyvista

        _check_properties(props, "Triangles3D.from_pyvista")
        return from_pyvista(mesh, **props)

    @classmethod
    def from_meshio(cls, mesh: meshio.Mesh, **props: Any) -> Triangles3D:
        """A mesh from a ``meshio.Mesh`` (its triangle cells), with ``"RGBA"``/``"RGB"`` cell
        or point data as ``color``; the winding is kept."""
        from ._convert import from_meshio

        _check_properties(props, "Triangles3D.from_meshio")
        return from_meshio(mesh, **props)

    def _repr_png_(self) -> bytes | None:
        from ._engines import repr_png

        return repr_png(self)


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
    _check_properties(props, "update_triangles")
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


def _check_properties(props: Mapping[str, Any], func: str) -> None:
    from ._engines import unexpected_keyword

    for k in props:
        if k not in _PROPERTIES:
            raise unexpected_keyword(func, k, _PROPERTIES)


def _check_tri(t: object) -> Triangles3D:
    if not isinstance(t, Triangles3D):
        raise TypeError(f"triangles: expected a Triangles3D, got {type(t).__name__}")
    return t


def is_scene(obj: object) -> bool:
    """True for a :class:`Triangles3D`, :class:`Points3D` or a (nested) list of them."""
    from ._points import Points3D

    if isinstance(obj, (Triangles3D, Points3D)):
        return True
    if isinstance(obj, (list, tuple)):
        return all(is_scene(o) for o in obj)
    return False


def scene_list(scene: object, arg: str = "scene") -> list[Any]:
    """Flattens a scene into a list of meshes and point sets.

    Raises
    ------
    TypeError
        When an element is neither a Triangles3D nor a Points3D.
    """
    from ._dask import StoredMesh, load_checked
    from ._points import Points3D

    out: list[Any] = []

    def walk(o: object) -> None:
        if isinstance(o, (Triangles3D, Points3D)):
            out.append(o)
        elif isinstance(o, StoredMesh):
            # a stored mesh (contour3d(..., out=...)) that fits in memory
            out.append(load_checked(o, arg))
        elif isinstance(o, (list, tuple)):
            for e in o:
                walk(e)
        else:
            raise TypeError(
                f"{arg}: expected a Triangles3D, a Points3D or a list of them, got {type(o).__name__}"
            )

    walk(scene)
    return out


