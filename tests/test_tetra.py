"""points_tetrahedra and lines_tetrahedra (misc3d 0.9-1)."""

from __future__ import annotations

import numpy as np
import pytest

import misc3d
from misc3d import Triangles3D, lines_tetrahedra, points_tetrahedra
from misc3d import _misc3d as native

A = np.array([0, 0, 0])
B = np.array([1, 0, 0])
C = np.array([0.5, np.sqrt(3) / 2, 0])
D = np.array([0.5, 1 / (2 * np.sqrt(3)), np.sqrt(2 / 3)])
UNIT = np.array([A, B, C, D]) - (A + B + C + D) / 4


def regular_volume(edge_scales) -> float:
    """Volume of the unit regular tetrahedron, scaled per axis."""
    return float(np.prod(edge_scales)) / (6 * np.sqrt(2))


def test_one_point_uses_size_directly():
    t = points_tetrahedra(1.0, 2.0, 3.0, size=0.5)
    assert isinstance(t, Triangles3D) and len(t) == 4 and len(t.vertices) == 4
    np.testing.assert_allclose(t.vertices, [1, 2, 3] + 0.5 * UNIT, atol=1e-15)
    # misc3d's faces (B, A, C), (A, B, D), (B, C, D), (C, A, D).
    np.testing.assert_array_equal(t.faces, [[1, 0, 2], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    np.testing.assert_allclose(t.vertices.mean(axis=0), [1, 2, 3], atol=1e-15)
    # Outward and closed.
    assert t.signed_volume() == pytest.approx(regular_volume([0.5] * 3), rel=1e-12)
    c = t.edge_census()
    assert c["boundary"] == c["nonmanifold"] == c["inconsistent"] == 0
    assert t.area() == pytest.approx(np.sqrt(3) * 0.25, rel=1e-12)


def test_size_scales_by_the_data_range_per_axis():
    x, y, z = [0, 10, 4], [0, 2, 1], [5, 6, 45]
    t = points_tetrahedra(x, y, z, size=[0.1, 0.2, 0.01], color="red", alpha=0.5)
    s = np.array([0.1 * 10, 0.2 * 2, 0.01 * 40])
    assert len(t) == 12
    for k, p in enumerate(zip(x, y, z)):
        np.testing.assert_allclose(
            t.vertices[4 * k : 4 * k + 4], np.array(p) + s * UNIT, atol=1e-13
        )
    assert t.signed_volume() == pytest.approx(3 * regular_volume(s), rel=1e-12)
    np.testing.assert_allclose(t.color, [[1, 0, 0, 1]])
    np.testing.assert_allclose(t.alpha, [0.5])
    c = t.edge_census()
    assert (c["boundary"], c["euler"]) == (0, 6)  # three spheres


def test_flat_axis_borrows_the_widest_range():
    t = points_tetrahedra([0, 4], [0, 2], [1, 1], size=0.25)
    s = np.array([1.0, 0.5, 1.0])
    np.testing.assert_allclose(t.vertices[:4], [0, 0, 1] + s * UNIT, atol=1e-14)


def test_default_colour_is_black_and_props_pass_through():
    t = points_tetrahedra([0, 1], [0, 1], [0, 1])
    np.testing.assert_allclose(t.color, [[0, 0, 0, 1]])
    t = points_tetrahedra(
        [0, 1],
        [0, 1],
        [0, 1],
        color=lambda x, y, z: np.where(x > 0.5, "red", "blue"),
        material="shiny",
        smooth=1,
    )
    assert t.material.name == "shiny" and t.smooth == 1
    np.testing.assert_allclose(t.color[:4], np.tile([0, 0, 1, 1], (4, 1)))
    np.testing.assert_allclose(t.color[4:], np.tile([1, 0, 0, 1], (4, 1)))
    assert misc3d.pointsTetrahedra is points_tetrahedra


@pytest.mark.parametrize(
    "args, kwargs, exc, arg",
    [
        (([0, 1], [0], [0, 1]), {}, ValueError, "y"),
        (([0, 1], [0, 1], [0, 1, 2]), {}, ValueError, "z"),
        (([0, np.nan], [0, 1], [0, 1]), {}, ValueError, "x"),
        (([0, 1], [0, 1], [0, 1]), {"size": 0}, ValueError, "size"),
        (([0, 1], [0, 1], [0, 1]), {"size": [1, 2, 3, 4]}, ValueError, "size"),
        ((["a", "b"], [0, 1], [0, 1]), {}, TypeError, "x"),
        (([0, 1], [0, 1], [0, 1]), {"color": "nocolour"}, ValueError, "nocolour"),
    ],
)
def test_points_bad_input(args, kwargs, exc, arg):
    with pytest.raises(exc, match=arg):
        points_tetrahedra(*args, **kwargs)


# -- lines ---------------------------------------------------------------------------------


def line_points(starts, ends, delta=None):
    return native.tetra_line_points(
        np.ascontiguousarray(starts, dtype=float), np.ascontiguousarray(ends, dtype=float), delta
    )


def test_axis_segment_points_are_evenly_spaced():
    p = line_points([[0, 0, 0]], [[1, 0, 0]], [0.1, 0.1, 0.1])
    np.testing.assert_allclose(p[:, 0], np.linspace(0, 1, 11), atol=1e-12)
    np.testing.assert_array_equal(p[:, 1:], 0)
    t = lines_tetrahedra([0, 1], [0, 0], [0, 0], delta=0.1, lwd=0.02)
    assert len(t) == 44
    # Centres are the points: each tetrahedron's mean vertex.
    centres = t.vertices.reshape(-1, 4, 3).mean(axis=1)
    np.testing.assert_allclose(centres, p, atol=1e-12)
    # lwd scales by the points' range along x, and the flat y, z axes borrow it.
    np.testing.assert_allclose(t.vertices[:4] - p[0], 0.02 * UNIT, atol=1e-14)


def bresenham_reference(p0, p1, delta):
    """misc3d's walk with one delta on all axes, written out."""
    d = np.array(p1, float) - p0
    steps = np.abs(d) / delta
    drive = int(np.argmax(steps))  # ties: first axis, as misc3d's >= chain
    L = steps[drive]
    others = [a for a in range(3) if a != drive]
    err = {o: 2 * steps[o] - L for o in others}
    v = np.array(p0, float)
    inc = np.where(d < 0, -delta, delta)
    out = []
    for _ in range(int(np.floor(L + 1e-9))):
        out.append(v.copy())
        for o in others:
            if err[o] > 0:
                v[o] += inc[o]
                err[o] -= 2 * L
            err[o] += 2 * steps[o]
        v[drive] += inc[drive]
    out.append(v.copy())
    return np.array(out)


@pytest.mark.parametrize(
    "p0, p1, delta",
    [
        ([0, 0, 0], [10, -5, 3], 1.0),
        ([100, 100, 257], [257, 257, 100], 15.7),
        ([1, 2, 3], [1.5, 2.7, 0.2], 0.05),
    ],
)
def test_bresenham_matches_misc3d_walk(p0, p1, delta):
    got = line_points([p0], [p1], [delta] * 3)
    want = bresenham_reference(p0, p1, delta)
    np.testing.assert_allclose(got, want, atol=1e-9)
    # Points stay close to the segment: within one step of it.
    d = np.array(p1, float) - p0
    u = d / np.linalg.norm(d)
    rel = got - p0
    off = rel - np.outer(rel @ u, u)
    assert np.linalg.norm(off, axis=1).max() <= np.sqrt(3) * delta


def test_help_page_example():
    # linesTetrahedra's help page: two diagonals of the cube [100, 257]^3.
    x = np.array([[100, 257], [100, 257]])
    z = np.array([[100, 257], [257, 100]])
    t = lines_tetrahedra(x, x, z, lwd=0.4, color="red")
    # Default delta: 157 / 10 per axis -> 11 points a segment.
    assert len(t) == 4 * 22
    centres = t.vertices.reshape(-1, 4, 3).mean(axis=1)
    np.testing.assert_allclose(centres[0], [100, 100, 100])
    np.testing.assert_allclose(centres[10], [257, 257, 257], atol=1e-9)
    np.testing.assert_allclose(centres[11], [100, 100, 257])
    np.testing.assert_allclose(centres[21], [257, 257, 100], atol=1e-9)
    np.testing.assert_allclose(t.color, [[1, 0, 0, 1]])
    assert misc3d.linesTetrahedra is lines_tetrahedra


def test_default_delta_per_axis_follows_the_segment():
    # Extents 10, 2, 5: delta (1, 0.2, 0.5), ten steps on every axis; the end is reached.
    t = lines_tetrahedra([0, 10], [0, 2], [0, 5])
    centres = t.vertices.reshape(-1, 4, 3).mean(axis=1)
    assert len(centres) == 11
    np.testing.assert_allclose(centres[-1], [10, 2, 5], atol=1e-9)
    np.testing.assert_allclose(np.diff(centres, axis=0), np.tile([1, 0.2, 0.5], (10, 1)), atol=1e-9)


def test_degenerate_segment_is_one_tetrahedron():
    t = lines_tetrahedra([1, 1], [2, 2], [3, 3], lwd=0.1)
    assert len(t) == 4
    np.testing.assert_allclose(t.vertices, [1, 2, 3] + 0.1 * UNIT, atol=1e-15)


@pytest.mark.parametrize(
    "args, kwargs, exc, arg",
    [
        (([0, 1, 2], [0, 1], [0, 1]), {}, ValueError, "x"),
        (([0, 1], np.zeros((2, 2)), [0, 1]), {}, ValueError, "y"),
        (([0, 1], [0, 1], [0, np.inf]), {}, ValueError, "x, y, z"),
        (([0, 1], [0, 1], [0, 1]), {"delta": 0}, ValueError, "delta"),
        (([0, 1e6], [0, 1], [0, 1]), {"delta": 1e-6}, ValueError, "delta"),
        (([0, 1], [0, 1], [0, 1]), {"lwd": -1}, ValueError, "lwd"),
    ],
)
def test_lines_bad_input(args, kwargs, exc, arg):
    with pytest.raises(exc, match=arg):
        lines_tetrahedra(*args, **kwargs)
