"""The scene: :class:`Triangles3D` meshes, :class:`Points3D` point sets and their
:class:`Material`, the objects every engine draws.

This module sits below the engines: it imports the native module, the colours, the shared
argument rules, the conversions to other packages (which import those packages only when
asked) and the engine dispatch (:mod:`misc3d._engines`), through which ``_repr_png_`` and
``export`` reach the engine above without importing it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _convert, _engines
from . import _misc3d as _native
from ._checks import unexpected_keyword
from ._colors import ColorSpec, colormap, resolve_colors

if TYPE_CHECKING:
    import meshio
    import pyvista
    import trimesh

__all__ = [
    "MATERIALS",
    "Material",
    "MaterialSpec",
    "Points3D",
    "SceneSpec",
    "Triangles3D",
    "check_properties",
    "is_scene",
    "resolve_material",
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
        check_properties(props, "Triangles3D.update")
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
        return _engines.export(self, path, format=format, orientation=orientation)

    # -- other packages -----------------------------------------------------------------------

    def oriented(self, orientation: str = "outward") -> Triangles3D:
        """The mesh wound ``"outward"`` (a closed mesh then encloses a positive signed volume),
        ``"inward"``, or as it is (``"keep"``). A mesh turned over swaps ``color`` and
        ``color2`` and negates its normals, so it draws the same picture."""
        return _convert.orient(self, orientation)

    def to_trimesh(self, orientation: str = "outward") -> trimesh.Trimesh:
        """A ``trimesh.Trimesh``: vertices, faces, vertex normals and per-face RGBA colours
        (the outside's, alpha folded in). ``orientation`` as in :meth:`oriented`; the default
        ``"outward"`` gives a positive ``volume`` for a closed mesh. Needs ``trimesh``."""
        return _convert.to_trimesh(self, orientation)

    def to_pyvista(self, orientation: str = "outward") -> pyvista.PolyData:
        """A ``pyvista.PolyData``: points, triangles, point data ``"Normals"`` and uint8 cell
        data ``"RGBA"`` (the active scalars; ``mesh.plot(rgba=True)``). Needs ``pyvista``."""
        return _convert.to_pyvista(self, orientation)

    def to_meshio(self, orientation: str = "outward") -> meshio.Mesh:
        """A ``meshio.Mesh``: points, a ``"triangle"`` block, point data ``"Normals"`` and
        float cell data ``"RGBA"`` in [0, 1]. Needs ``meshio``."""
        return _convert.to_meshio(self, orientation)

    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh, **props: Any) -> Triangles3D:
        """A mesh from a ``trimesh.Trimesh``: vertices, faces, and its face (or vertex)
        colours as ``color``; the winding is kept. ``props`` (``color``, ``material``, ...)
        win over the colours."""
        check_properties(props, "Triangles3D.from_trimesh")
        return _convert.from_trimesh(cls, mesh, **props)

    @classmethod
    def from_pyvista(cls, mesh: pyvista.PolyData, **props: Any) -> Triangles3D:
        """A mesh from a ``pyvista.PolyData`` (triangulated where needed), with RGB(A) cell
        or point data as ``color``; the winding is kept."""
        check_properties(props, "Triangles3D.from_pyvista")
        return _convert.from_pyvista(cls, mesh, **props)

    @classmethod
    def from_meshio(cls, mesh: meshio.Mesh, **props: Any) -> Triangles3D:
        """A mesh from a ``meshio.Mesh`` (its triangle cells), with ``"RGBA"``/``"RGB"`` cell
        or point data as ``color``; the winding is kept."""
        check_properties(props, "Triangles3D.from_meshio")
        return _convert.from_meshio(cls, mesh, **props)

    def _repr_png_(self) -> bytes | None:
        return _engines.repr_png(self)


def check_properties(props: Mapping[str, Any], func: str) -> None:
    """Refuses keywords that are not mesh properties, naming the public function ``func``."""
    for k in props:
        if k not in _PROPERTIES:
            raise unexpected_keyword(func, k, _PROPERTIES)


class Points3D:
    """Points with per-point colours and alphas, drawn as round sprites or single pixels.

    Parameters
    ----------
    positions : (K, 3) array_like
        Point coordinates.
    colors : (K, 4) or (1, 4) array_like
        RGBA colours in [0, 1].
    alphas : (K,) or (1,) array_like
        Opacities in [0, 1] (multiplied with the colours' own alpha).
    radius : float
        Sprite radius in data units.
    sprites : bool
        Round sprites of ``radius`` (True) or points (False).

    Examples
    --------
    :func:`image3d` makes them; a scene may mix points and meshes:

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 20)
    >>> v = np.exp(-np.add.outer(np.add.outer(x**2, x**2), x**2))
    >>> pts = misc3d.image3d(v, x, x, x, engine="none")
    >>> isinstance(pts, misc3d.Points3D), pts.positions.shape[1]
    (True, 3)
    """

    __slots__ = ("positions", "colors", "alphas", "radius", "sprites")

    def __init__(
        self,
        positions: ArrayLike,
        colors: ArrayLike,
        alphas: ArrayLike = 1.0,
        radius: float = 1.0,
        sprites: bool = True,
    ) -> None:
        p = np.ascontiguousarray(positions, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"positions: expected a (K, 3) array, got shape {p.shape}")
        c = np.ascontiguousarray(np.atleast_2d(np.asarray(colors, dtype=np.float64)))
        if c.shape[1] != 4 or len(c) not in (1, len(p)):
            raise ValueError(f"colors: expected (1, 4) or ({len(p)}, 4), got {c.shape}")
        a = np.ascontiguousarray(np.atleast_1d(np.asarray(alphas, dtype=np.float64)))
        if a.ndim != 1 or len(a) not in (1, len(p)):
            raise ValueError(f"alphas: expected 1 or {len(p)} values, got shape {a.shape}")
        if not np.all((a >= 0) & (a <= 1)):
            raise ValueError("alphas: values must lie in [0, 1]")
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"radius: must be a positive number, got {radius}")
        for arr in (p, c, a):
            arr.setflags(write=False)
        self.positions: NDArray[np.float64] = p
        self.colors: NDArray[np.float64] = c
        self.alphas: NDArray[np.float64] = a
        self.radius = float(radius)
        self.sprites = bool(sprites)

    def __len__(self) -> int:
        return len(self.positions)

    def __repr__(self) -> str:
        kind = "sprites" if self.sprites else "points"
        return f"Points3D({len(self)} {kind}, radius={self.radius:g})"

    def bounds(self) -> NDArray[np.float64]:
        """``(2, 3)`` array of the minimum and maximum coordinates."""
        if len(self.positions) == 0:
            return np.full((2, 3), np.nan)
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    def _repr_png_(self) -> bytes | None:
        return _engines.repr_png(self)

    def _props(self) -> dict[str, Any]:
        return {"radius": self.radius, "sprites": self.sprites}


def is_scene(obj: object) -> bool:
    """True for a :class:`Triangles3D`, :class:`Points3D` or a (nested) list of them."""
    if isinstance(obj, (Triangles3D, Points3D)):
        return True
    if isinstance(obj, (list, tuple)):
        return all(is_scene(o) for o in obj)
    return False


#: A scene: a mesh, a point set, or a (nested) list of them.
SceneSpec = Union[Triangles3D, Points3D, Sequence[Any]]
