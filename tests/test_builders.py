"""surface_triangles and parametric3d against misc3d's numbers and analytic values."""

from __future__ import annotations

import numpy as np
import pytest

import misc3d
from conftest import soup_rows


def test_surface_triangles_paraboloid_parity() -> None:
    x = np.linspace(-1, 1, 30)
    s = misc3d.surface_triangles(x, x, lambda x, y: x**2 + y**2, color2="green")
    assert len(s) == 1682 and len(s.vertices) == 900
    assert s.area() == pytest.approx(7.44370478, abs=1e-8)
    assert s.signed_volume() == pytest.approx(-0.8846611177, abs=1e-9)
    c = s.edge_census()
    assert (c["boundary"], c["manifold"], c["inconsistent"], c["euler"]) == (116, 2465, 0, 1)
    # misc3d's own triangle soup, row for row (same order, same corners)
    ref = soup_rows("f_surfaceTriangles_paraboloid.csv")
    got = np.c_[s.v1, s.v2, s.v3]
    np.testing.assert_allclose(got, ref, atol=1e-12)
    # the matrix form gives the same mesh
    m = misc3d.surface_triangles(x, x, np.add.outer(x**2, x**2))
    np.testing.assert_array_equal(m.vertices, s.vertices)
    np.testing.assert_array_equal(s.color2, [[0, 1, 0, 1]])


def test_surface_triangles_nan_dropped_with_warning() -> None:
    x = np.arange(4.0)
    z = np.zeros((4, 4))
    z[0, 0] = np.nan
    # cell (0, 0) is even: both its triangles (A,B,C), (A,C,D) touch the NaN corner A
    with pytest.warns(RuntimeWarning, match="dropped 2 of 18 triangles"):
        s = misc3d.surface_triangles(x, x, z)
    assert len(s) == 16 and len(s.vertices) == 15
    assert s.area() == pytest.approx(9 - 1)


def test_parametric_revolution_parity() -> None:
    p = misc3d.parametric3d(
        lambda u, v: u,
        lambda u, v: np.sin(v) * (u**3 + 2 * u**2 - 2 * u + 2) / 5,
        lambda u, v: np.cos(v) * (u**3 + 2 * u**2 - 2 * u + 2) / 5,
        umin=-2.3, umax=1.3, vmin=0, vmax=2 * np.pi, engine="none",
    )
    assert len(p) == 19602
    assert p.area() == pytest.approx(20.56983671, abs=1e-7)
    assert p.signed_volume() == pytest.approx(4.451045578, abs=1e-8)
    np.testing.assert_array_equal(p.color, [[1, 1, 1, 1]])
    ref = soup_rows("e_parametric3d_revolution.csv.gz")
    np.testing.assert_allclose(np.c_[p.v1, p.v2, p.v3], ref, atol=1e-9)


def test_parametric_torus_analytic() -> None:
    R, r = 2.0, 0.5
    u = np.linspace(0, 2 * np.pi, 201)
    t = misc3d.parametric3d(
        lambda u, v: (R + r * np.cos(v)) * np.cos(u),
        lambda u, v: (R + r * np.cos(v)) * np.sin(u),
        lambda u, v: r * np.sin(v),
        u=u, v=u, draw=False,
    )
    assert t.area() == pytest.approx(4 * np.pi**2 * R * r, rel=1e-3)
    assert abs(t.signed_volume()) == pytest.approx(2 * np.pi**2 * R * r**2, rel=1e-3)


def test_parametric_u_vectors_win_and_ranges() -> None:
    t = misc3d.parametric3d(lambda u, v: u, lambda u, v: v, lambda u, v: 0 * u,
                            u=[0, 1, 2], v=[0, 1], umin=-5, umax=5, vmin=0, vmax=1, draw=False)
    assert len(t) == 4 and t.vertices[:, 0].max() == 2
    t = misc3d.parametric3d(lambda u, v: u, lambda u, v: v, lambda u, v: 0 * u,
                            umin=0, umax=1, vmin=0, vmax=1, n=5, engine="none")
    assert len(t) == 32 and t.area() == pytest.approx(1.0)


def test_builder_bad_input() -> None:
    x = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match=r"f: expected a matrix of shape \(5, 5\)"):
        misc3d.surface_triangles(x, x, np.zeros((4, 5)))
    with pytest.raises(ValueError, match=r"f: the function returned an array of shape \(3,\)"):
        misc3d.surface_triangles(x, x, lambda x, y: np.zeros(3))
    with pytest.raises(ValueError, match="x: expected a 1-D vector"):
        misc3d.surface_triangles(np.zeros((2, 2)), x, lambda x, y: x)
    with pytest.raises(ValueError, match="u: give u or both umin and umax"):
        misc3d.parametric3d(lambda u, v: u, lambda u, v: v, lambda u, v: u, vmin=0, vmax=1)
    with pytest.raises(ValueError, match=r"fy: the function returned an array of shape \(2, 2\)"):
        misc3d.parametric3d(lambda u, v: u, lambda u, v: np.zeros((2, 2)), lambda u, v: u,
                            u=x, v=x, draw=False)
    with pytest.raises(TypeError, match="fz: expected a vectorised function"):
        misc3d.parametric3d(lambda u, v: u, lambda u, v: v, 3, u=x, v=x)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="engine: unknown engine 'opengl'"):
        misc3d.parametric3d(lambda u, v: u, lambda u, v: v, lambda u, v: u, u=x, v=x, engine="opengl")
    with pytest.raises(ValueError, match="material: unknown material"):
        misc3d.surface_triangles(x, x, lambda x, y: x, material="wood")
