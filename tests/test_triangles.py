"""Triangles3D: the three input forms, properties, transforms, bad input, aliases."""

from __future__ import annotations

import numpy as np
import pytest

import misc3d
from conftest import REFERENCE
from misc3d import Triangles3D, make_triangles

TET_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
TET_F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # outward


def tet() -> Triangles3D:
    return make_triangles(TET_V.T, TET_F.T)


def test_indexed_form_and_measures() -> None:
    t = tet()
    assert len(t) == 4
    assert t.vertices.shape == (4, 3) and t.vertices.dtype == np.float64
    assert t.faces.dtype == np.int32
    assert t.area() == pytest.approx(1.5 + np.sqrt(3) / 2)
    assert t.signed_volume() == pytest.approx(1 / 6)
    c = t.edge_census()
    assert (c["boundary"], c["manifold"], c["inconsistent"], c["euler"]) == (0, 6, 0, 2)
    np.testing.assert_array_equal(t.v1, TET_V[TET_F[:, 0]])
    np.testing.assert_array_equal(t.v3, TET_V[TET_F[:, 2]])
    n = t.normals
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1)
    np.testing.assert_allclose(n[0], -np.ones(3) / np.sqrt(3))
    fn = t.face_normals
    np.testing.assert_allclose(fn[0], [0, 0, -1])


def test_three_forms_agree() -> None:
    t = tet()
    c3 = make_triangles(t.v1, t.v2, t.v3)
    soup = np.stack([t.v1, t.v2, t.v3], axis=1).reshape(-1, 3)
    c1 = make_triangles(soup)
    for m in (c3, c1):
        assert len(m) == 4 and len(m.vertices) == 4  # exactly equal corners welded
        np.testing.assert_array_equal(m.v1, t.v1)
        np.testing.assert_array_equal(m.v2, t.v2)
        assert m.area() == pytest.approx(t.area())


def test_welding_merges_only_exact_duplicates() -> None:
    a = np.array([[0.0, 0, 0], [1 + 1e-12, 0, 0]])
    b = np.array([[1.0, 0, 0], [1, 1, 0]])
    c = np.array([[0.0, 1, 0], [-0.0, 1, 0]])  # -0.0 == 0.0
    m = make_triangles(a, b, c)
    assert len(m.vertices) == 5
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [3, 4, 2]])


def test_properties_default_and_update() -> None:
    t = tet()
    np.testing.assert_array_equal(t.color, [[1, 0, 0, 1]])
    assert t.color2 is None and t.fill and t.smooth == 0 and t.col_mesh is None
    assert t.material.name == "default" and t.material.as_tuple() == (0.3, 0.7, 0.1, 10.0, 0.0)
    u = misc3d.update_triangles(t, color="blue", alpha=[0.1, 0.2, 0.3, 0.4], material="metal", smooth=2)
    np.testing.assert_array_equal(u.color, [[0, 0, 1, 1]])
    np.testing.assert_array_equal(u.alpha, [0.1, 0.2, 0.3, 0.4])
    assert u.material.as_tuple() == (0.45, 0.45, 1.5, 25.0, 0.5) and u.smooth == 2
    assert u.vertices is t.vertices  # geometry shared, not copied
    np.testing.assert_array_equal(t.color, [[1, 0, 0, 1]])  # original untouched
    m = t.update(material={"ambient": 0.2, "specular": 0.5})
    assert m.material.as_tuple() == (0.2, 0.7, 0.5, 10.0, 0.0)


def test_colour_callable_gets_midpoints() -> None:
    t = tet()
    seen = {}

    def colfun(x, y, z):  # type: ignore[no-untyped-def]
        seen["xyz"] = np.c_[x, y, z]
        return ["red" if xi > 0.3 else "blue" for xi in x]

    u = t.update(color=colfun)
    np.testing.assert_allclose(seen["xyz"], TET_V[TET_F].mean(axis=1))
    mids = TET_V[TET_F].mean(axis=1)
    want = np.array([[1, 0, 0, 1] if m[0] > 0.3 else [0, 0, 1, 1] for m in mids])
    np.testing.assert_array_equal(u.color, want)
    with pytest.raises(ValueError, match="color: the colour function returned 2 colours for 4"):
        t.update(color=lambda x, y, z: ["red", "blue"])


def test_transforms() -> None:
    t = tet()
    np.testing.assert_allclose(misc3d.translate_triangles(t, 1, 2, 3).vertices, TET_V + [1, 2, 3])
    np.testing.assert_allclose(misc3d.scale_triangles(t, 2).vertices, TET_V * 2)
    np.testing.assert_allclose(misc3d.scale_triangles(t, 2, 3).vertices, TET_V * [2, 3, 2])
    r = np.array([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    rot = misc3d.transform_triangles(t, r)
    np.testing.assert_allclose(rot.vertices, TET_V @ r[:3, :3].T)
    assert rot.area() == pytest.approx(t.area())
    h = np.diag([1.0, 1, 1, 2])
    np.testing.assert_allclose(t.transform(h).vertices, TET_V / 2)
    assert t.scale(2).signed_volume() == pytest.approx(8 / 6)


def test_bad_input_names_the_argument() -> None:
    with pytest.raises(ValueError, match="v1"):
        make_triangles(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="v1: a triangle soup needs a multiple of 3 rows"):
        make_triangles(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="v2, v3: corner arrays must have the same length"):
        make_triangles(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="v1: vertices must be finite"):
        make_triangles(np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]))
    with pytest.raises(ValueError, match=r"v2: indices must lie in \[0, 3\]"):
        make_triangles(TET_V.T, TET_F.T + 1)
    with pytest.raises(ValueError, match=r"v2: expected a \(3, N\)"):
        make_triangles(TET_V.T, TET_F)
    with pytest.raises(TypeError, match="v2: expected an integer"):
        make_triangles(TET_V.T, np.array([["a", "b", "c"]] * 3))
    with pytest.raises(ValueError, match="material: unknown material 'plastic'"):
        tet().update(material="plastic")
    with pytest.raises(ValueError, match="alpha: expected 1 or 4 values"):
        tet().update(alpha=[0.5, 0.5])
    with pytest.raises(ValueError, match=r"alpha: values must lie in \[0, 1\]"):
        tet().update(alpha=1.5)
    with pytest.raises(ValueError, match="color: expected 1 or 4 values"):
        tet().update(color=["red", "blue"])
    with pytest.raises(ValueError, match="smooth"):
        tet().update(smooth=-1)
    with pytest.raises(TypeError, match=r"Triangles3D.update\(\) got an unexpected keyword argument .colour.; did you mean .color.\?"):
        tet().update(colour="red")
    with pytest.raises(ValueError, match="matrix: expected a 4x4"):
        tet().transform(np.eye(3))
    with pytest.raises(TypeError, match="triangles: expected a Triangles3D"):
        misc3d.translate_triangles("mesh", 1)  # type: ignore[arg-type]


def test_teapot_parity() -> None:
    t = misc3d.datasets.teapot()
    assert (len(t.vertices), len(t)) == (1976, 3751)
    assert t.area() == pytest.approx(44.89640007, abs=1e-7)
    assert abs(t.signed_volume()) == pytest.approx(24.77834361, abs=1e-7)
    c = t.edge_census()
    assert (c["boundary"], c["manifold"], c["nonmanifold"], c["inconsistent"], c["euler"]) == (
        307, 5473, 0, 0, -53,
    )
    assert misc3d.teapot is misc3d.datasets.teapot


def test_datasets() -> None:
    v = misc3d.datasets.volcano()
    assert v.shape == (87, 61) and v.max() == 195 and v.min() == 94
    q = misc3d.datasets.quakes()
    assert set(q) == {"lat", "long", "depth", "mag"} and len(q["mag"]) == 1000
    assert q["lat"][0] == pytest.approx(-20.42) and q["depth"][0] == 562


def test_aliases_resolve_to_canonical() -> None:
    for alias, name in misc3d.ALIASES.items():
        assert getattr(misc3d, alias) is getattr(misc3d, name), alias
    for alias in ("makeTriangles", "maketriangles", "drawScene", "drawscene", "computeContour3d",
                  "drawScene_rgl", "phongLighting", "persplighting", "exportScene"):
        assert alias in misc3d.__all__
    assert REFERENCE.is_dir()


def test_is_scene_and_scene_list() -> None:
    from misc3d._parts import scene_list
    from misc3d._scene import is_scene

    t = tet()
    assert is_scene(t) and is_scene([t, [t]]) and not is_scene([t, 3])
    assert len(scene_list([t, [t, t]])) == 3
    with pytest.raises(TypeError, match="scene: expected a Triangles3D"):
        scene_list([t, "x"])
