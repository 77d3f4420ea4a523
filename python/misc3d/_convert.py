"""Meshes in and out: trimesh, PyVista and meshio objects, and the mesh files :func:`read_mesh` reads.

The packages are imported only when a conversion is asked for (they are optional: ``pip
install misc3d[interop]``).

Orientation: misc3d winds an isosurface so that ``(v2 - v1) × (v3 - v2)`` points towards
decreasing values (R's misc3d does the same), so a ball ``x² + y² + z² < r²`` encloses a
*negative* signed volume. Tools that expect outward normals (trimesh's ``volume``, 3D
printing) want the opposite; ``orientation="outward"`` turns such meshes over. A turned mesh
swaps ``color`` and ``color2`` (and negates its normals), so it shows the same picture.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import _misc3d as _native

if TYPE_CHECKING:
    import meshio
    import pyvista
    import trimesh

    from ._scene import Triangles3D

__all__ = [
    "ORIENTATIONS",
    "Orientation",
    "orient",
    "front_rgba",
    "to_trimesh",
    "to_pyvista",
    "to_meshio",
    "from_trimesh",
    "from_pyvista",
    "from_meshio",
    "read_parts",
]

Orientation = Literal["keep", "outward", "inward"]

#: The accepted ``orientation`` values.
ORIENTATIONS = ("keep", "outward", "inward")


def _need(module: str, extra: str = "interop") -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(
            f"this needs the optional package {module!r}: pip install {module} "
            f"(or misc3d[{extra}])"
        ) from None


def centred_volume(t: Triangles3D) -> float:
    """The signed volume about the mesh's centroid: the enclosed volume of a closed mesh
    (whatever the origin), and a stable sign for nearly closed or open ones."""
    v = np.asarray(t.vertices, dtype=np.float64)
    f = np.asarray(t.faces)
    if len(f) == 0:
        return 0.0
    c = v[np.unique(f)].mean(axis=0)
    a, b, d = v[f[:, 0]] - c, v[f[:, 1]] - c, v[f[:, 2]] - c
    return float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum() / 6.0)


def flipped(t: Triangles3D) -> Triangles3D:
    """``t`` turned over: each triangle's winding reversed, normals negated, ``color`` and
    ``color2`` swapped, so the picture is the same."""
    front = t.color if t.color2 is None else t.color2
    back = None if t.color2 is None else t.color
    n = None if t._normals is None else -np.asarray(t._normals)
    faces = np.ascontiguousarray(np.asarray(t.faces)[:, [0, 2, 1]])
    return type(t)._trusted(
        np.asarray(t.vertices),
        faces,
        n,
        color=front,
        color2=back,
        alpha=t.alpha,
        fill=t.fill,
        col_mesh=t.col_mesh,
        smooth=t.smooth,
        material=t.material,
    )


def orient(t: Triangles3D, orientation: str, arg: str = "orientation") -> Triangles3D:
    """``t`` with the winding ``orientation`` asks for (see the module notes).

    Raises
    ------
    ValueError
        For an unknown ``orientation``.
    """
    if orientation not in ORIENTATIONS:
        raise ValueError(f"{arg}: expected one of {ORIENTATIONS}, got {orientation!r}")
    if orientation == "keep":
        return t
    vol = centred_volume(t)
    if (orientation == "outward" and vol < 0) or (orientation == "inward" and vol > 0):
        return flipped(t)
    return t


def front_rgba(t: Triangles3D) -> NDArray[np.float64]:
    """``(N, 4)`` float RGBA of each triangle's front side with ``alpha`` folded in."""
    n = len(t)
    c = np.array(np.broadcast_to(t.color, (n, 4)), dtype=np.float64)
    c[:, 3] *= np.broadcast_to(t.alpha, (n,))
    return c


def _u8(c: NDArray[np.float64]) -> NDArray[np.uint8]:
    return np.asarray(np.floor(np.clip(c, 0.0, 1.0) * 255.0 + 0.5), dtype=np.uint8)


def to_trimesh(t: Triangles3D, orientation: str = "outward") -> trimesh.Trimesh:
    """A ``trimesh.Trimesh`` of ``t``: vertices, faces, vertex normals and per-face RGBA
    colours (the front side's, alpha folded in), turned ``"outward"`` by default so that
    ``volume`` is positive for a closed mesh."""
    trimesh_ = _need("trimesh")
    o = orient(t, orientation)
    return trimesh_.Trimesh(
        vertices=np.asarray(o.vertices, dtype=np.float64),
        faces=np.asarray(o.faces, dtype=np.int64),
        vertex_normals=np.asarray(o.normals, dtype=np.float64),
        face_colors=_u8(front_rgba(o)),
        process=False,
    )


def to_pyvista(t: Triangles3D, orientation: str = "outward") -> pyvista.PolyData:
    """A ``pyvista.PolyData`` of ``t``: points, triangles, point data ``"Normals"`` and cell
    data ``"RGBA"`` (uint8, the active scalars: ``mesh.plot(rgba=True)`` shows the colours),
    turned ``"outward"`` by default."""
    pv = _need("pyvista")
    o = orient(t, orientation)
    f = np.asarray(o.faces, dtype=np.int64)
    cells = np.hstack([np.full((len(f), 1), 3, dtype=np.int64), f]).ravel()
    mesh = pv.PolyData(np.asarray(o.vertices, dtype=np.float64), cells)
    mesh.point_data["Normals"] = np.asarray(o.normals, dtype=np.float64)
    mesh.cell_data["RGBA"] = _u8(front_rgba(o))
    mesh.set_active_scalars("RGBA", preference="cell")
    return mesh


def to_meshio(t: Triangles3D, orientation: str = "outward") -> meshio.Mesh:
    """A ``meshio.Mesh`` of ``t``: points, one ``"triangle"`` cell block, point data
    ``"Normals"`` and cell data ``"RGBA"`` (float in [0, 1]), turned ``"outward"`` by
    default."""
    meshio_ = _need("meshio")
    o = orient(t, orientation)
    return meshio_.Mesh(
        np.asarray(o.vertices, dtype=np.float64),
        [("triangle", np.asarray(o.faces, dtype=np.int64))],
        point_data={"Normals": np.asarray(o.normals, dtype=np.float64)},
        cell_data={"RGBA": [front_rgba(o)]},
    )


def _colors01(c: Any) -> NDArray[np.float64] | None:
    """Colours as float RGBA in [0, 1] from uint8 or float, 3 or 4 components."""
    a = np.asarray(c)
    if a.ndim != 2 or a.shape[1] not in (3, 4) or a.dtype.kind not in "fiu":
        return None
    a = a.astype(np.float64) / (255.0 if a.dtype.kind in "iu" or a.max(initial=0) > 1 else 1.0)
    if a.shape[1] == 3:
        a = np.hstack([a, np.ones((len(a), 1))])
    return np.clip(a, 0.0, 1.0)


def _per_face(vcol: NDArray[np.float64], faces: NDArray[Any]) -> NDArray[np.float64]:
    return np.asarray(vcol[faces].mean(axis=1))


def _make(
    cls: type[Triangles3D], v: Any, f: Any, colors: NDArray[np.float64] | None, **props: Any
) -> Triangles3D:
    if colors is not None:
        if len(colors) and np.all(colors == colors[0]):
            colors = colors[:1]
        props.setdefault("color", colors)
    return cls(np.asarray(v, dtype=np.float64), np.asarray(f), **props)


def from_trimesh(cls: type[Triangles3D], mesh: trimesh.Trimesh, **props: Any) -> Triangles3D:
    """A ``cls`` (:class:`Triangles3D`) from a ``trimesh.Trimesh`` (vertices, faces and, where set, its
    face or vertex colours, as per-triangle ``color``; the winding is kept). ``props`` are
    mesh properties (``color``, ``material``, ...) that win over the file's."""
    colors = None
    vis = getattr(mesh, "visual", None)
    if vis is not None and getattr(vis, "defined", False) and getattr(vis, "kind", None) in (
        "face",
        "vertex",
    ):
        colors = _colors01(vis.face_colors)
    return _make(cls, mesh.vertices, mesh.faces, colors, **props)


def from_pyvista(cls: type[Triangles3D], mesh: pyvista.PolyData, **props: Any) -> Triangles3D:
    """A ``cls`` (:class:`Triangles3D`) from a ``pyvista.PolyData`` (triangulated first where needed):
    points, triangles and colours from RGB(A) cell data (``"RGBA"``, ``"RGB"``, or the
    active scalars with 3 or 4 components) or point data (averaged per triangle)."""
    if not mesh.is_all_triangles:
        mesh = mesh.triangulate()
    faces = np.asarray(mesh.faces).reshape(-1, 4)[:, 1:]
    colors = None
    for data, per_point in ((mesh.cell_data, False), (mesh.point_data, True)):
        names = [k for k in ("RGBA", "RGB", "rgba", "rgb", "colors", "Colors") if k in data]
        names += [k for k in data.keys() if k not in names]
        for k in names:
            c = _colors01(data[k])
            if c is not None and (k in ("RGBA", "RGB", "rgba", "rgb", "colors", "Colors") or np.asarray(data[k]).dtype == np.uint8):
                colors = _per_face(c, faces) if per_point else c
                break
        if colors is not None:
            break
    return _make(cls, mesh.points, faces, colors, **props)


def from_meshio(cls: type[Triangles3D], mesh: meshio.Mesh, **props: Any) -> Triangles3D:
    """A ``cls`` (:class:`Triangles3D`) from a ``meshio.Mesh``: its triangle cells (all blocks) and
    colours from cell data ``"RGBA"``/``"RGB"`` (or point data of those names, averaged per
    triangle).

    Raises
    ------
    ValueError
        When the mesh has no triangle cells.
    """
    blocks = [i for i, c in enumerate(mesh.cells) if c.type == "triangle"]
    if not blocks:
        raise ValueError("mesh: the meshio mesh has no triangle cells")
    faces = np.concatenate([np.asarray(mesh.cells[i].data) for i in blocks])
    colors = None
    for k in ("RGBA", "RGB", "rgba", "rgb", "colors"):
        if k in mesh.cell_data:
            cs = [_colors01(mesh.cell_data[k][i]) for i in blocks]
            if all(c is not None for c in cs):
                colors = np.concatenate([c for c in cs if c is not None])
                break
        if k in mesh.point_data:
            c = _colors01(mesh.point_data[k])
            if c is not None:
                colors = _per_face(c, faces)
                break
    return _make(cls, mesh.points, faces, colors, **props)


def _read_stl(path: str) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:5].lower() == b"solid" and b"facet" in data[:1024]:
        rows = [
            [float(t) for t in line.split()[1:4]]
            for line in data.decode(errors="replace").splitlines()
            if line.strip().startswith("vertex")
        ]
        corners = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    else:
        if len(data) < 84:
            raise ValueError(f"path: {path!r} is not an STL file (too short)")
        n = int.from_bytes(data[80:84], "little")
        if len(data) < 84 + 50 * n:
            raise ValueError(f"path: {path!r}: truncated STL ({n} triangles announced)")
        rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n, offset=84)
        corners = rec["v"].reshape(-1, 3).astype(np.float64)
    verts, faces = _native.mesh_weld(np.ascontiguousarray(corners))
    return verts, faces


def read_parts(path: str | os.PathLike[str]) -> list[tuple[Any, Any, dict[str, Any]]]:
    """The meshes of a mesh file (what :func:`misc3d.read_mesh` reads) as ``(vertices, faces,
    properties)``: per-triangle colours (per-vertex ones averaged) and alphas. Raises as
    :func:`misc3d.read_mesh` says."""
    p = os.fspath(path)
    suffix = os.path.splitext(p)[1].lower()
    if suffix == ".stl":
        v, f = _read_stl(p)
        return [(v, f, {})]
    if suffix in (".idtf", ".asy"):
        raise ValueError(
            f"path: {suffix} files are programs for other tools (U3D, Asymptote); read_mesh "
            "reads .off, .ply, .obj, .glb and .stl"
        )
    if suffix not in (".off", ".ply", ".obj", ".glb", ".gltf"):
        raise ValueError(
            f"path: unsupported file type {suffix!r}; read_mesh reads .off, .ply, .obj, .glb "
            "and .stl"
        )
    if not os.path.exists(p):
        raise FileNotFoundError(p)
    loader = getattr(_native, "load_mesh_file", None)
    if loader is None:
        raise RuntimeError("read_mesh: this build of misc3d has no mesh readers (feature 'view')")
    parts = loader(p)
    if suffix == ".obj" and len(parts) > 1:
        # the OBJ reader splits objects by material: one mesh again, per-face colours
        vs, fs, cs, als, off = [], [], [], [], 0
        for v0, f0, c0, a0 in parts:
            v1 = np.asarray(v0, dtype=np.float64).reshape(-1, 3)
            f1 = np.asarray(f0, dtype=np.int64).reshape(-1, 3)
            vs.append(v1)
            fs.append(f1 + off)
            cs.append(np.broadcast_to(np.asarray(c0).reshape(-1, 4), (len(f1), 4)))
            als.append(np.broadcast_to(np.asarray(a0).ravel(), (len(f1),)))
            off += len(v1)
        parts = [(np.concatenate(vs), np.concatenate(fs), np.concatenate(cs), np.concatenate(als))]
    out = []
    for v, f, c, a in parts:
        colors = np.asarray(c, dtype=np.float64)
        if len(colors) > 1 and np.all(colors == colors[0]):
            colors = colors[:1]
        alpha = np.asarray(a, dtype=np.float64)
        if len(alpha) > 1 and np.all(alpha == alpha[0]):
            alpha = alpha[:1]
        vv = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        ff = np.asarray(f).reshape(-1, 3)
        out.append((vv, ff, {"color": colors.reshape(-1, 4), "alpha": alpha}))
    return out
