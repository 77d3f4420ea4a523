"""export_scene: every format re-read by an independent reader (trimesh, meshio, pygltflib) or
parsed here, and compared with the scene: geometry, colours, alpha."""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path

import meshio
import numpy as np
import pygltflib
import pytest
import trimesh

import misc3d
from misc3d import Points3D, Triangles3D, export_scene

# -- scenes ----------------------------------------------------------------------------------


def tetra_scene() -> Triangles3D:
    """Three tetrahedra (12 faces), each face its own colour, per-face alpha."""
    cols = ["red", "green", "blue", "#11223380"] * 3
    alpha = np.linspace(0.25, 1.0, 12)
    return misc3d.points_tetrahedra(
        [0, 1, 2], [0, 1, 3], [0, 0, 1], size=0.2, color=cols, alpha=alpha
    )


def uniform_mesh() -> Triangles3D:
    """A surface with one colour, opaque."""
    x = np.linspace(-1, 1, 6)
    return misc3d.make_triangles(
        *_grid_corners(x, x, lambda a, b: a * a - b * b), color="steelblue"
    )


def _grid_corners(x, y, f):
    v1, v2, v3 = [], [], []
    for i in range(len(x) - 1):
        for j in range(len(y) - 1):
            a = (x[i], y[j], f(x[i], y[j]))
            b = (x[i + 1], y[j], f(x[i + 1], y[j]))
            c = (x[i + 1], y[j + 1], f(x[i + 1], y[j + 1]))
            d = (x[i], y[j + 1], f(x[i], y[j + 1]))
            v1 += [a, a]
            v2 += [b, c]
            v3 += [c, d]
    return np.array(v1), np.array(v2), np.array(v3)


@pytest.fixture(scope="module")
def scene() -> list[Triangles3D]:
    return [misc3d.datasets.teapot(), tetra_scene(), uniform_mesh().update(alpha=0.6)]


def expected_rgba(t: Triangles3D) -> np.ndarray:
    """Per-face RGBA with the mesh alpha folded in."""
    c = np.array(np.broadcast_to(t.color, (len(t), 4)), dtype=float)
    c[:, 3] *= np.broadcast_to(t.alpha, (len(t),))
    return c


def merged(scene: list[Triangles3D]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    verts, faces, cols, off = [], [], [], 0
    for t in scene:
        verts.append(t.vertices)
        faces.append(t.faces + off)
        cols.append(expected_rgba(t))
        off += len(t.vertices)
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(cols)


def triangles(scene: list[Triangles3D]) -> np.ndarray:
    """(N, 3, 3) corner coordinates of every face of the scene."""
    return np.concatenate([t.vertices[t.faces] for t in scene])


def tri_keys(tris: np.ndarray, decimals: int = 5) -> list[tuple]:
    """Order-independent keys: each triangle's corners rounded, rotated to start at the
    smallest corner (keeps the winding)."""
    keys = []
    for tri in np.round(np.asarray(tris, dtype=float), decimals) + 0.0:
        rows = [tuple(r) for r in tri]
        k = min(range(3), key=lambda i: rows[i])
        keys.append(tuple(rows[k:] + rows[:k]))
    return keys


def byte(c: np.ndarray) -> np.ndarray:
    return np.clip(np.round(np.asarray(c) * 255), 0, 255).astype(np.uint8)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


# -- OFF ---------------------------------------------------------------------------------------


def test_off_trimesh_geometry_and_text_header(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.off")
    v, f, c = merged(scene)
    m = trimesh.load(path, process=False)
    np.testing.assert_array_equal(m.vertices, v)
    np.testing.assert_array_equal(m.faces, f)

    lines = Path(path).read_text().splitlines()
    assert lines[0] == "OFF"
    assert lines[1].startswith("# misc3d: face colours")
    nv, nf, ne = map(int, lines[2].split())
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    assert (nv, nf) == (len(v), len(f))
    assert ne == len(np.unique(edges, axis=0)) != 3 * nf  # misc3d's header bug: 3 * nf
    # plain faces (meshio and PyVista read them), the colours as '#c' comments after them
    body = np.array([ln.split() for ln in lines[3 + nv : 3 + nv + nf]], dtype=float)
    assert body.shape == (nf, 4)
    np.testing.assert_array_equal(body[:, 0], 3)
    np.testing.assert_array_equal(body[:, 1:4], f)
    cols = np.array([ln.split()[1:] for ln in lines[3 + nv + nf :]], dtype=float)
    assert all(ln.startswith("#c ") for ln in lines[3 + nv + nf :])
    np.testing.assert_array_equal(cols, c)
    np.testing.assert_array_equal(
        np.array([ln.split() for ln in lines[3 : 3 + nv]], dtype=float), v
    )


def test_off_format_name_appends_the_extension(tmp_path):
    t = tetra_scene()
    assert export_scene(t, tmp_path / "scene", format="OFF") == str(tmp_path / "scene.off")
    assert (tmp_path / "scene.off").exists()
    # Already there: not doubled.
    assert export_scene(t, str(tmp_path / "x.off"), format="off") == str(tmp_path / "x.off")


# -- PLY ---------------------------------------------------------------------------------------


# The writers' checks below keep misc3d's winding (orientation="keep"); the outward default of
# PLY, OBJ, STL and GLB is tested in test_ecosystem.py.


def test_ply_trimesh_and_meshio(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.ply", orientation="keep")
    assert Path(path).read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    m = trimesh.load(path, process=False)
    got = m.vertices[m.faces]
    # Per-face-coloured meshes are split, uniform ones are not: compare triangles in order.
    np.testing.assert_allclose(got, triangles(scene), atol=1e-5, rtol=1e-6)
    # The teapot and the surface keep their indexed vertices (1976 + 50 shared), the
    # tetrahedra get 3 per face.
    assert len(m.vertices) == 1976 + 3 * 12 + len(scene[2].vertices)
    # Every corner carries its face's colour and alpha.
    face_cols = m.visual.vertex_colors[m.faces]
    want = byte(np.concatenate([expected_rgba(t) for t in scene]))
    for k in range(3):
        np.testing.assert_array_equal(face_cols[:, k], want)

    mm = meshio.read(path)
    np.testing.assert_allclose(mm.points, m.vertices, atol=1e-6)
    np.testing.assert_array_equal(mm.cells_dict["triangle"], m.faces)
    # meshio reads PLY's uchar as int8: view the bytes unsigned.
    for k, name in enumerate(["red", "green", "blue", "alpha"]):
        np.testing.assert_array_equal(
            mm.point_data[name].view(np.uint8), m.visual.vertex_colors[:, k]
        )


# -- STL ---------------------------------------------------------------------------------------


def test_stl_trimesh_and_meshio(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.stl", orientation="keep")
    want = triangles(scene)
    data = Path(path).read_bytes()
    assert len(data) == 84 + 50 * len(want)
    m = trimesh.load(path, process=False)
    np.testing.assert_allclose(m.triangles, want, atol=1e-5, rtol=1e-6)
    # The stored normals are the faces' (misc3d's orientation).
    n = np.frombuffer(data[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", 9), ("a", "<u2")]))[
        "n"
    ]
    cr = np.cross(want[:, 1] - want[:, 0], want[:, 2] - want[:, 1])
    ok = np.linalg.norm(cr, axis=1) > 1e-12
    np.testing.assert_allclose(n[ok], cr[ok] / np.linalg.norm(cr[ok], axis=1)[:, None], atol=1e-5)
    mm = meshio.read(path)
    np.testing.assert_allclose(mm.points[mm.cells_dict["triangle"]], want, atol=1e-5, rtol=1e-6)


# -- OBJ + MTL ---------------------------------------------------------------------------------


def test_obj_trimesh_materials_and_meshio_geometry(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.obj", orientation="keep")
    assert (tmp_path / "s.mtl").exists()
    sc = trimesh.load(path, process=False)
    assert isinstance(sc, trimesh.Scene)
    # Colour (rgba) of every triangle, by its corner coordinates.
    want = {}
    for t in scene:
        for key, c in zip(tri_keys(t.vertices[t.faces]), expected_rgba(t)):
            want[key] = c
    seen = 0
    for g in sc.geometry.values():
        mat = g.visual.material
        kd = np.asarray(mat.kwargs["kd"], dtype=float)
        d = float(mat.kwargs["d"][0])
        for key in tri_keys(g.vertices[g.faces]):
            c = want[key]
            np.testing.assert_allclose(kd, c[:3], atol=1e-12)
            assert d == pytest.approx(c[3], abs=1e-12)
            seen += 1
    assert seen == sum(len(t) for t in scene)
    assert len({k for g in sc.geometry.values() for k in tri_keys(g.vertices[g.faces])}) == len(
        set(want)
    )

    mm = meshio.read(path)
    v, f, _ = merged(scene)
    np.testing.assert_allclose(mm.points, v, atol=1e-12)
    np.testing.assert_array_equal(np.concatenate([c.data for c in mm.cells]), f)
    np.testing.assert_allclose(
        mm.point_data["obj:vn"], np.concatenate([t.normals for t in scene]), atol=1e-12
    )


# -- GLB ---------------------------------------------------------------------------------------


def _accessor(gl: pygltflib.GLTF2, blob: bytes, i: int) -> np.ndarray:
    acc = gl.accessors[i]
    view = gl.bufferViews[acc.bufferView]
    dt = {5126: "<f4", 5125: "<u4"}[acc.componentType]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    a = np.frombuffer(blob, dtype=dt, count=acc.count * width, offset=start)
    return a.reshape(acc.count, width) if width > 1 else a


def test_glb_pygltflib_colours_alpha_and_geometry(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.glb", orientation="keep")
    gl = pygltflib.GLTF2().load(path)
    blob = gl.binary_blob()
    assert gl.asset.version == "2.0"
    assert len(gl.meshes) == 3
    root = gl.nodes[gl.scenes[gl.scene].nodes[0]]
    np.testing.assert_allclose(root.rotation, [-np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    for t, gm in zip(scene, gl.meshes):
        (prim,) = gm.primitives
        assert prim.mode == 4
        pos = _accessor(gl, blob, prim.attributes.POSITION)
        nrm = _accessor(gl, blob, prim.attributes.NORMAL)
        idx = _accessor(gl, blob, prim.indices).reshape(-1, 3)
        np.testing.assert_allclose(pos[idx], t.vertices[t.faces], atol=1e-5, rtol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1, atol=1e-6)
        acc = gl.accessors[prim.attributes.POSITION]
        np.testing.assert_allclose(acc.min, pos.min(axis=0))
        np.testing.assert_allclose(acc.max, pos.max(axis=0))
        mat = gl.materials[prim.material]
        rgba = expected_rgba(t)
        base = np.array(mat.pbrMetallicRoughness.baseColorFactor)
        if len(t.color) == 1:
            assert prim.attributes.COLOR_0 is None
            np.testing.assert_array_equal(idx, t.faces)
            np.testing.assert_allclose(linear_to_srgb(base[:3]), rgba[0, :3], atol=1e-9)
            assert base[3] == pytest.approx(rgba[0, 3])
        else:
            np.testing.assert_array_equal(base, 1.0)
            col = _accessor(gl, blob, prim.attributes.COLOR_0)
            face_col = col[idx]  # (N, 3, 4): the three corners of each face
            for k in range(3):
                np.testing.assert_allclose(
                    linear_to_srgb(face_col[:, k, :3]), rgba[:, :3], atol=1e-6
                )
                np.testing.assert_allclose(face_col[:, k, 3], rgba[:, 3], atol=1e-7)
        assert mat.alphaMode == ("BLEND" if (rgba[:, 3] < 1).any() else "OPAQUE")
        assert mat.doubleSided


def test_glb_trimesh_scene_geometry(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s.glb", orientation="keep")
    sc = trimesh.load(path, process=False)
    assert len(sc.geometry) == 3
    # The root node turns z-up into y-up: (x, y, z) -> (x, z, -y).
    dumped = sc.to_geometry()
    back = dumped.vertices[:, [0, 2, 1]] * [1, -1, 1]
    got = sorted(tri_keys(back[dumped.faces], 4))
    assert got == sorted(tri_keys(triangles(scene), 4))


def test_glb_bare_mesh_opaque(tmp_path):
    t = uniform_mesh()
    gl = pygltflib.GLTF2().load(export_scene(t, tmp_path / "u.glb"))
    assert gl.materials[0].alphaMode == "OPAQUE"
    assert len(gl.meshes) == 1


# -- IDTF --------------------------------------------------------------------------------------


def parse_idtf(text: str) -> dict:
    """A small IDTF reader: nested ``KEY [args] { ... }`` blocks and ``KEY values`` lines."""
    tokens = re.findall(r'"[^"]*"|\{|\}|[^\s{}]+|\n', text)
    pos = 0

    def block() -> list:
        nonlocal pos
        items: list = []
        line: list = []
        while pos < len(tokens):
            tok = tokens[pos]
            pos += 1
            if tok == "\n":
                if line:
                    items.append(("line", line))
                    line = []
            elif tok == "{":
                items.append(("block", line, block()))
                line = []
            elif tok == "}":
                if line:
                    items.append(("line", line))
                return items
            else:
                line.append(tok)
        return items

    return {"items": block()}


def find(items: list, *head: str) -> list:
    return [it for it in items if it[0] == "block" and tuple(it[1][: len(head)]) == head]


def value(items: list, key: str) -> list[str]:
    (hit,) = [it[1][1:] for it in items if it[0] == "line" and it[1][0] == key]
    return hit


def rows(items: list, key: str) -> np.ndarray:
    (b,) = find(items, key)
    return np.array([ln for kind, ln in b[2] if kind == "line"], dtype=float)


def test_idtf_structure(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s", format="IDTF")
    assert path.endswith("s.idtf")
    text = Path(path).read_text()
    assert text.startswith('FILE_FORMAT "IDTF"\nFORMAT_VERSION 100\n')
    assert text.count("{") == text.count("}")
    top = parse_idtf(text)["items"]
    assert len(find(top, "NODE", '"MODEL"')) == len(scene)
    (models,) = find(top, "RESOURCE_LIST", '"MODEL"')
    (materials,) = find(top, "RESOURCE_LIST", '"MATERIAL"')
    (shaders,) = find(top, "RESOURCE_LIST", '"SHADER"')
    shader_res = find(shaders[2], "RESOURCE")
    assert len(shader_res) == len(scene)
    assert [
        any(ln == ["ATTRIBUTE_USE_VERTEX_COLOR", '"TRUE"'] for kind, ln in r[2] if kind == "line")
        for r in shader_res
    ] == [len(t.color) > 1 for t in scene]
    assert value(models[2], "RESOURCE_COUNT") == [str(len(scene))]
    res = find(models[2], "RESOURCE")
    mats = find(materials[2], "RESOURCE")
    assert len(res) == len(mats) == len(scene)
    for t, r, m in zip(scene, res, mats):
        (mesh,) = find(r[2], "MESH")
        body = mesh[2]
        assert value(body, "FACE_COUNT") == [str(len(t))]
        assert value(body, "MODEL_POSITION_COUNT") == [str(len(t.vertices))]
        assert value(body, "MODEL_NORMAL_COUNT") == [str(len(t.vertices))]
        np.testing.assert_array_equal(rows(body, "MESH_FACE_POSITION_LIST"), t.faces)
        np.testing.assert_array_equal(rows(body, "MESH_FACE_NORMAL_LIST"), t.faces)
        np.testing.assert_array_equal(rows(body, "MODEL_POSITION_LIST"), t.vertices)
        np.testing.assert_allclose(rows(body, "MODEL_NORMAL_LIST"), t.normals, atol=1e-15)
        rgba = expected_rgba(t)
        diffuse = np.array(value(m[2], "MATERIAL_DIFFUSE"), dtype=float)
        np.testing.assert_array_equal(diffuse, rgba[0, :3])
        assert float(value(m[2], "MATERIAL_OPACITY")[0]) == rgba[0, 3]
        ncol = int(value(body, "MODEL_DIFFUSE_COLOR_COUNT")[0])
        if len(t.color) == 1:
            assert ncol == 0
        else:
            pal = rows(body, "MODEL_DIFFUSE_COLOR_LIST")
            idx = rows(body, "MESH_FACE_DIFFUSE_COLOR_LIST").astype(int)
            assert ncol == len(pal) == len(np.unique(rgba, axis=0))
            np.testing.assert_array_equal(idx[:, 0], idx[:, 2])
            np.testing.assert_array_equal(pal[idx[:, 0]], rgba)


def test_idtf_bare_triangles3d(tmp_path):
    # misc3d fails on a bare Triangles3D ("$ operator is invalid for atomic vectors").
    t = uniform_mesh()
    top = parse_idtf(Path(export_scene(t, tmp_path / "one.idtf")).read_text())["items"]
    assert len(find(top, "NODE", '"MODEL"')) == 1


# -- ASY ---------------------------------------------------------------------------------------


def test_asy_structure_colours_in_unit_range(scene, tmp_path):
    path = export_scene(scene, tmp_path / "s", format="ASY")
    assert path.endswith("s.asy")
    text = Path(path).read_text()
    v, f, c = merged(scene)
    num = r"(-?[0-9.eE+-]+)"
    V = re.findall(rf"^V\[(\d+)\] = \({num}, {num}, {num}\);$", text, re.M)
    F = re.findall(r"^F\[(\d+)\] = triface_\((\d+), (\d+), (\d+)\);$", text, re.M)
    M = re.findall(rf"^M\[(\d+)\] = rgb\({num}, {num}, {num}\) \+ opacity\({num}\);$", text, re.M)
    assert [int(r[0]) for r in V] == list(range(len(v)))
    np.testing.assert_array_equal(np.array([r[1:] for r in V], dtype=float), v)
    np.testing.assert_array_equal(np.array([r[1:] for r in F], dtype=int), f + 1)
    m = np.array([r[1:] for r in M], dtype=float)
    assert m.shape == (len(f), 4)
    assert m.max() <= 1.0  # misc3d wrote col2rgb's 0-255
    np.testing.assert_array_equal(m, c)
    assert "import three;" in text and text.rstrip().endswith("draw(surface(F), M);")


def test_asy_opaque_scene_has_no_opacity(tmp_path):
    text = Path(export_scene(uniform_mesh(), tmp_path / "o.asy")).read_text()
    assert "opacity" not in text
    rgb = re.findall(r"^M\[\d+\] = rgb\(([^)]*)\);$", text, re.M)
    assert len(rgb) == len(uniform_mesh())
    np.testing.assert_allclose(
        np.array([r.split(",") for r in rgb], dtype=float),
        np.broadcast_to(uniform_mesh().color[:, :3], (len(rgb), 3)),
    )


# -- point sets ---------------------------------------------------------------------------------


def point_set() -> Points3D:
    rng = np.random.default_rng(5)
    pos = rng.normal(size=(20, 3))
    cols = np.column_stack([rng.uniform(size=(20, 3)), np.full(20, 0.8)])
    return Points3D(pos, cols, alphas=np.linspace(0.1, 1, 20), radius=0.1)


def test_points_in_ply_are_extra_vertices(tmp_path):
    t, p = tetra_scene(), point_set()
    path = export_scene([t, p], tmp_path / "p.ply")
    m = trimesh.load(path, process=False)
    np.testing.assert_allclose(m.vertices[3 * len(t) :], p.positions, atol=1e-6)
    assert m.faces.max() < 3 * len(t)  # no face uses the points
    want = p.colors.copy()
    want[:, 3] *= p.alphas
    np.testing.assert_array_equal(m.visual.vertex_colors[3 * len(t) :], byte(want))
    mm = meshio.read(path)
    assert len(mm.points) == 3 * len(t) + len(p)


def test_points_in_glb_are_a_points_primitive(tmp_path):
    t, p = tetra_scene(), point_set()
    path = export_scene([p, t], tmp_path / "p.glb")
    gl = pygltflib.GLTF2().load(path)
    blob = gl.binary_blob()
    (prim,) = [pr for m in gl.meshes for pr in m.primitives if pr.mode == 0]
    np.testing.assert_allclose(
        _accessor(gl, blob, prim.attributes.POSITION), p.positions, atol=1e-6
    )
    col = _accessor(gl, blob, prim.attributes.COLOR_0)
    np.testing.assert_allclose(linear_to_srgb(col[:, :3]), p.colors[:, :3], atol=1e-6)
    np.testing.assert_allclose(col[:, 3], 0.8 * p.alphas, atol=1e-7)
    assert gl.materials[prim.material].alphaMode == "BLEND"
    sc = trimesh.load(path, process=False)
    clouds = [g for g in sc.geometry.values() if isinstance(g, trimesh.PointCloud)]
    assert len(clouds) == 1 and len(clouds[0].vertices) == len(p)


# -- API details and bad input ------------------------------------------------------------------


def test_method_pathlike_and_return_value(tmp_path):
    t = tetra_scene()
    out = t.export(tmp_path / "m.stl")
    assert out == str(tmp_path / "m.stl") and os.path.getsize(out) == 84 + 50 * len(t)
    assert misc3d.exportScene is export_scene
    # format given explicitly wins over the suffix
    out = export_scene(t, tmp_path / "m.dat", format="ply")
    assert out.endswith("m.dat.ply")
    assert trimesh.load(out, process=False).faces.shape == (len(t), 3)


def test_empty_and_nested_scenes(tmp_path):
    t = tetra_scene()
    out = export_scene([[t], [t]], tmp_path / "n.off")
    assert Path(out).read_text().splitlines()[2] == f"{2 * len(t.vertices)} {2 * len(t)} {2 * 18}"
    empty = Triangles3D(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32))
    gl = pygltflib.GLTF2().load(export_scene([empty, t], tmp_path / "e.glb", orientation="keep"))
    assert len(gl.meshes) == 1


def test_unknown_format_names_the_argument(tmp_path):
    with pytest.raises(ValueError, match="format"):
        export_scene(tetra_scene(), tmp_path / "x", format="VRML")
    with pytest.raises(TypeError, match="format"):
        export_scene(tetra_scene(), tmp_path / "x", format=3)
    with pytest.raises(ValueError, match="path"):
        export_scene(tetra_scene(), tmp_path / "x.wrl")
    with pytest.raises(ValueError, match="path"):
        export_scene(tetra_scene(), tmp_path / "noext")


def test_non_scene_is_a_type_error(tmp_path):
    with pytest.raises(TypeError, match="scene"):
        export_scene(np.zeros((3, 3)), tmp_path / "x.off")
    with pytest.raises(TypeError, match="scene"):
        export_scene([tetra_scene(), "teapot"], tmp_path / "x.off")
    pts = Points3D(np.zeros((2, 3)), np.ones((1, 4)))
    for ext in ("off", "idtf", "asy", "obj", "stl"):
        with pytest.raises(TypeError, match="scene: element 1 is a Points3D"):
            export_scene([tetra_scene(), pts], tmp_path / f"x.{ext}")
        assert not (tmp_path / f"x.{ext}").exists()


def test_unwritable_path_is_an_os_error(tmp_path):
    with pytest.raises(OSError, match="no-such-dir"):
        export_scene(tetra_scene(), tmp_path / "no-such-dir" / "x.glb")
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    with pytest.raises(OSError):
        export_scene(tetra_scene(), blocker / "x.obj")
    # A directory where the file should go.
    (tmp_path / "d.off").mkdir()
    with pytest.raises(OSError):
        export_scene(tetra_scene(), tmp_path / "d.off")


def test_glb_binary_layout(tmp_path):
    data = Path(export_scene(tetra_scene(), tmp_path / "t.glb")).read_bytes()
    magic, version, length = struct.unpack("<4sII", data[:12])
    assert (magic, version, length) == (b"glTF", 2, len(data))
    jlen, jtype = struct.unpack("<I4s", data[12:20])
    assert jtype == b"JSON" and jlen % 4 == 0
    blen, btype = struct.unpack("<I4s", data[20 + jlen : 28 + jlen])
    assert btype == b"BIN\x00" and 28 + jlen + blen == len(data)


def test_float32_vertices_export_exactly(tmp_path):
    # contour3d may hand out float32 vertices: the text formats write their exact values.
    t = uniform_mesh()
    t32 = Triangles3D(t.vertices.astype(np.float32), t.faces, color="orange")
    m = trimesh.load(export_scene(t32, tmp_path / "f.off"), process=False)
    np.testing.assert_array_equal(m.vertices, t32.vertices.astype(np.float64))
    m = trimesh.load(export_scene(t32, tmp_path / "f.ply"), process=False)
    np.testing.assert_array_equal(m.vertices, t32.vertices)
