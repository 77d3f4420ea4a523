"""contour3d / compute_contour3d: parity with misc3d 0.9-1, topology, inputs, errors."""

from __future__ import annotations

import gc
import json
import threading
import time
import tracemalloc

import numpy as np
import pytest

import misc3d
from conftest import REFERENCE, soup_rows
from fields import ball, nmix3
from misc3d import _misc3d as native

REF = json.loads((REFERENCE / "misc3d-r.json").read_text())


def soup_vertices(name: str) -> np.ndarray:
    a = soup_rows(name)
    return np.unique(np.round(a.reshape(-1, 3), 6), axis=0)


def census(t) -> dict:
    return t.edge_census()


# -- parity with misc3d ---------------------------------------------------------------------
# Tolerances: vertices are the same edge points as misc3d's (same interpolation, same grid),
# stored as float32 (relative error ~6e-8), and on smooth data the triangulations coincide, so
# triangle and vertex counts are exact and areas/volumes agree to ~1e-6 relative.


@pytest.mark.parametrize("key,n", [("a_ball_len20", 20), ("b_ball_len64", 64), ("b_ball_len128", 128)])
def test_ball_matches_misc3d(key, n):
    ref = REF[key]
    x = np.linspace(-2, 2, n)
    t = misc3d.contour3d(ball, 4, x, x, x, engine="none")
    assert len(t) == ref["n_triangles"]
    assert len(t.vertices) == ref["n_unique_vertices"]
    assert t.area() == pytest.approx(ref["area"], rel=1e-5)
    assert t.signed_volume() == pytest.approx(ref["volume_signed"], rel=1e-5)
    c = census(t)
    assert (c["boundary"], c["nonmanifold"], c["inconsistent"], c["euler"]) == (0, 0, 0, 2)
    assert t.vertices.dtype == np.float32 and t.faces.dtype == np.int32
    # Gradient normals: unit, pointing toward decreasing f (inwards for the ball).
    nrm = t.normals.astype(float)
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1, atol=1e-5)
    assert np.all(np.sum(nrm * t.vertices, axis=1) < 0)


def test_ball_vertices_are_misc3d_vertices():
    x = np.linspace(-2, 2, 20)
    t = misc3d.contour3d(ball, 4, x, x, x, engine="none")
    ours = np.unique(np.round(t.vertices.astype(float), 6), axis=0)
    theirs = soup_vertices("a_ball_len20.csv")
    assert ours.shape == theirs.shape == (1656, 3)
    assert np.abs(ours - theirs).max() < 2e-6


def test_corner_masked_ball_matches_misc3d():
    ref = REF["c_ball_len20_corner_masked"]
    x = np.linspace(-2, 2, 20)
    t = misc3d.contour3d(ball, 4, x, x, x, mask=lambda x, y, z: (x > 0) | (y > 0) | (z > 0), engine="none")
    assert len(t) == ref["n_triangles"] == 2839
    assert len(t.vertices) == ref["n_unique_vertices"]
    assert t.area() == pytest.approx(ref["area"], rel=1e-5)
    c = census(t)
    assert (c["boundary"], c["nonmanifold"], c["inconsistent"], c["euler"]) == (57, 0, 0, 1)
    ours = np.unique(np.round(t.vertices.astype(float), 6), axis=0)
    assert np.abs(ours - soup_vertices("c_ball_len20_corner_masked.csv")).max() < 2e-6


def test_nmix3_five_levels_match_misc3d():
    ref = REF["d_nmix3_len40"]
    x = np.linspace(-2, 2, 40)
    levels = ref["levels"]
    ts = misc3d.contour3d(nmix3, levels, x, x, x, engine="none", color=misc3d.heat_colors(5),
                          alpha=np.linspace(0.1, 0.5, 5))
    assert isinstance(ts, list) and len(ts) == 5
    for t, r, a in zip(ts, ref["per_level"], np.linspace(0.1, 0.5, 5)):
        assert len(t) == r["n_triangles"]
        assert len(t.vertices) == r["n_unique_vertices"]
        assert t.area() == pytest.approx(r["area"], rel=2e-4)
        # Where two cells' quads are split along the other diagonal than misc3d's tables, the
        # volume moves by the thin tetrahedron between them, the area by less: 3e-4 and 2e-4
        # relative at most here (the counts are exact).
        assert t.signed_volume() == pytest.approx(r["volume_signed"], rel=3e-4)
        assert census(t)["euler"] == r["euler_characteristic"]
        assert t.alpha[0] == pytest.approx(a)
    assert not np.allclose(ts[0].color, ts[4].color)
    ours = np.unique(np.round(ts[2].vertices.astype(float), 6), axis=0)
    assert np.abs(ours - soup_vertices("d_nmix3_len40_level3_0.125.csv")).max() < 2e-6


def test_separate_splits_components():
    x = np.linspace(-2, 2, 40)
    parts = misc3d.contour3d(nmix3, [0.125, 0.2], x, x, x, engine="none", separate=True)
    # misc3d-r.md: components per level [.., 2 (0.125), .., 1 (0.2)].
    assert len(parts) == 3
    whole = misc3d.contour3d(nmix3, 0.125, x, x, x, engine="none")
    assert len(parts[0]) + len(parts[1]) == len(whole)
    for p in parts:
        c = census(p)
        assert c["boundary"] == 0 and c["euler"] == 2


# -- topology -------------------------------------------------------------------------------


def test_crack_reproducers_are_closed():
    for key in ("h_crack_reproducer_any", "h_crack_reproducer_case12_complemented"):
        v = np.array(REF[key]["values_R_array_order"]).reshape((3, 2, 2), order="F")
        t = misc3d.contour3d(v, 0, engine="none")
        c = census(t)
        assert c["nonmanifold"] == 0 and c["inconsistent"] == 0
        # Boundary edges only on the walls of the 3x2x2 box (x = 0 or 2, y/z = 0 or 1).
        e = np.sort(np.concatenate([t.faces[:, [0, 1]], t.faces[:, [1, 2]], t.faces[:, [2, 0]]]), axis=1)
        u, cnt = np.unique(e, axis=0, return_counts=True)
        hi = np.array([2, 1, 1])
        for a, b in u[cnt == 1]:
            p, q = t.vertices[a], t.vertices[b]
            assert np.any(((p == 0) & (q == 0)) | ((p == hi) & (q == hi))), (p, q)


def test_random_fields_are_manifold_and_rotation_invariant():
    rng = np.random.default_rng(3)
    for trial in range(60):
        shape = tuple(rng.integers(3, 9, size=3))
        if trial % 3 == 0:
            v = rng.integers(-2, 3, size=shape).astype(np.int8)  # exact ties at level 0
            level = 0
        else:
            v = rng.standard_normal(shape)
            level = 0.2
        t = misc3d.contour3d(v, level, engine="none")
        c = census(t)
        assert (c["nonmanifold"], c["inconsistent"], c["duplicate_faces"]) == (0, 0, 0)
        sig = (len(t), len(t.vertices), c["euler"], c["boundary"])
        for w in (np.rot90(v, 1, axes=(0, 1)), v.transpose(2, 0, 1), v[::-1], np.asfortranarray(v)):
            tw = misc3d.contour3d(w, level, engine="none")
            cw = census(tw)
            assert (len(tw), len(tw.vertices), cw["euler"], cw["boundary"]) == sig


def test_torus_euler_zero_and_uneven_grid():
    x = np.linspace(-1.6, 1.6, 41)
    t = misc3d.contour3d(lambda x, y, z: (np.sqrt(x**2 + y**2) - 1) ** 2 + z**2, 0.16, x, x, x, engine="none")
    c = census(t)
    assert c["boundary"] == 0 and c["euler"] == 0
    # Uneven grid: vertices are mapped through the grid (sphere of radius 2 stays round).
    g = np.sign(np.linspace(-1, 1, 33)) * np.abs(np.linspace(-1, 1, 33)) ** 0.8 * 2.5
    s = misc3d.contour3d(ball, 4, g, g, g, engine="none")
    r = np.linalg.norm(s.vertices.astype(float), axis=1)
    assert np.abs(r - 2).max() < 0.05
    assert census(s)["euler"] == 2


# -- inputs ---------------------------------------------------------------------------------


def test_dtypes_and_layouts_give_the_same_mesh():
    x = np.linspace(-2, 2, 24)
    v = ball(*np.meshgrid(x, x, x, indexing="ij"))
    base = misc3d.contour3d(v, 4, x, x, x, engine="none")
    variants = [
        v.astype(np.float32),
        np.asfortranarray(v),
        np.ascontiguousarray(v.transpose(2, 1, 0)).transpose(2, 1, 0),
    ]
    for w in variants:
        t = misc3d.contour3d(w, 4, x, x, x, engine="none")
        assert len(t) == len(base) and t.area() == pytest.approx(base.area(), rel=1e-5)
    iv = np.round(v * 10).astype(np.int16)
    for w in (iv, iv.astype(np.int64), iv.astype(np.uint8), iv.astype(np.uint16)):
        t = misc3d.contour3d(w, 39.5, x, x, x, engine="none")
        assert len(t) > 0 and census(t)["boundary"] == 0
    # Binary data: every ambiguous face is an exact tie; bool, uint8 and float give one mesh.
    cs = [census(misc3d.contour3d(w, 0.5, x, x, x, engine="none"))
          for w in (v < 4, (v < 4).astype(np.uint8), (v < 4).astype(float))]
    assert cs[0] == cs[1] == cs[2]
    assert (cs[0]["boundary"], cs[0]["nonmanifold"], cs[0]["inconsistent"]) == (0, 0, 0)
    # A strided view (every other point) is read in place too.
    t = misc3d.contour3d(v[::2, ::2, ::2], 4, x[::2], x[::2], x[::2], engine="none")
    c = misc3d.contour3d(v[::2, ::2, ::2].copy(), 4, x[::2], x[::2], x[::2], engine="none")
    assert census(t) == census(c) and t.area() == pytest.approx(c.area(), rel=1e-6)


def test_memmap_is_read_without_a_copy(tmp_path):
    x = np.linspace(-2, 2, 64)
    v = ball(*np.meshgrid(x, x, x, indexing="ij")).astype(np.float32)
    mm = np.lib.format.open_memmap(tmp_path / "v.npy", mode="w+", dtype=np.float32, shape=v.shape)
    mm[:] = v
    mm.flush()
    ro = np.load(tmp_path / "v.npy", mmap_mode="r")
    tracemalloc.start()
    t = misc3d.contour3d(ro, 4, x, x, x, engine="none")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # numpy allocations are traced, the mesh's own arrays among them (numpy allocates them); a
    # copy or cast of the volume would show its 1 MiB on top.
    mesh = t._vertices.nbytes + t._normals.nbytes + t._faces.nbytes
    assert mesh <= peak < mesh + v.nbytes / 4
    assert len(t) == REF["b_ball_len64"]["n_triangles"]


def test_large_meshes_are_handed_over_and_equal_the_gathered_ones():
    # Past the hold limit (4 MiB of chunk outputs by default; 0 here) the kernel appends the
    # chunks to the mesh's own arrays, which numpy takes over; below it, numpy's arrays are
    # filled from the held chunks. Same mesh either way, as ordinary numpy arrays.
    v = np.random.default_rng(3).standard_normal((30, 34, 70)).astype(np.float32)
    g = [np.arange(n, dtype=float) for n in v.shape]
    gathered = native.contour3d_mesh(v, 0.1, *g, None)
    before = native._set_contour_hold_limit(0)
    try:
        handed = native.contour3d_mesh(v, 0.1, *g, None)
    finally:
        native._set_contour_hold_limit(before)
    assert len(gathered[2]) > 50_000
    for a, b, dt in zip(gathered, handed, (np.float32, np.float32, np.int32)):
        assert b.dtype == dt and b.shape == a.shape and b.shape[1] == 3
        assert b.flags.c_contiguous and b.flags.writeable
        np.testing.assert_array_equal(a, b)
    nv, faces = len(gathered[0]), handed[2]
    expect = faces.copy()
    del gathered, handed
    # the faces outlive their sibling arrays, intact
    assert faces.min() == 0 and faces.max() == nv - 1
    np.testing.assert_array_equal(faces, expect)


def test_large_mesh_arrays_are_reused_after_numpy_frees_them():
    # A large mesh's arrays (1 MiB or more each) go back to the kernel when numpy frees them
    # and are written again by the next large mesh; whatever views remain keep them alive.
    # (A mesh is gathered into arrays of its own past the hold limit, 0 here.)
    before = native._set_contour_hold_limit(0)
    try:
        reuse_checks()
    finally:
        native._set_contour_hold_limit(before)


def reuse_checks() -> None:
    native._kept_mesh_bytes(True)
    v = np.random.default_rng(5).standard_normal((70, 120, 120)).astype(np.float32)
    g = [np.arange(n, dtype=float) for n in v.shape]
    first = native.contour3d_mesh(v, 0.0, *g, None)
    for a in first:
        assert a.nbytes >= 16 << 20
        assert type(a.base).__name__ == "LentRows"
        assert a.flags.c_contiguous and a.flags.writeable
    del a
    faces = first[2]
    expect = [a.copy() for a in first]
    view = first[1][5:10]
    del first
    gc.collect()
    # the vertex array is back; the faces are still referenced, the normals through `view`
    kept = native._kept_mesh_bytes()
    assert expect[0].nbytes <= kept < expect[0].nbytes + expect[2].nbytes
    np.testing.assert_array_equal(view, expect[1][5:10])
    del faces
    gc.collect()
    assert native._kept_mesh_bytes() >= kept + expect[2].nbytes
    kept = native._kept_mesh_bytes()
    second = native.contour3d_mesh(v, 0.0, *g, None)
    assert native._kept_mesh_bytes() < kept
    for a, b in zip(second, expect):
        np.testing.assert_array_equal(a, b)
    del a, b
    # writing into a lent array and freeing it is safe; all three come back
    second[0][:] = 7.0
    del second, view
    gc.collect()
    assert native._kept_mesh_bytes() >= sum(a.nbytes for a in expect)
    assert native._kept_mesh_bytes(True) == 0


def test_gil_is_released():
    v = np.random.default_rng(0).standard_normal((160, 160, 160)).astype(np.float32)
    ticks = []
    done = threading.Event()

    def work():
        misc3d.contour3d(v, 0, engine="none")
        done.set()

    th = threading.Thread(target=work)
    th.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    assert len(ticks) > 5


def test_nan_cells_are_skipped_and_levels_outside_range_are_empty():
    x = np.linspace(-2, 2, 20)
    v = ball(*np.meshgrid(x, x, x, indexing="ij"))
    w = v.copy()
    w[10, 10, 0] = np.nan
    t = misc3d.contour3d(w, 4, x, x, x, engine="none")
    full = misc3d.contour3d(v, 4, x, x, x, engine="none")
    assert 0 < len(t) < len(full)
    assert np.isfinite(t.vertices).all()
    assert census(t)["nonmanifold"] == 0
    for lev in (-1, 100, v.max()):
        e = misc3d.contour3d(v, lev, x, x, x, engine="none")
        assert isinstance(e, misc3d.Triangles3D) and len(e) == 0


def test_per_level_properties_and_masks():
    x = np.linspace(-2, 2, 20)
    ts = misc3d.contour3d(
        ball, [1, 2, 3], x, x, x, draw=False,
        color=["red", "blue"], material=["shiny", "metal", "dull"], smooth=[0, 1, 2],
        fill=[True, False, True], mask=[None, lambda x, y, z: x > 0, np.ones((20, 20, 20), bool)],
    )
    assert [t.material.name for t in ts] == ["shiny", "metal", "dull"]
    assert [t.smooth for t in ts] == [0, 1, 2]
    assert [t.fill for t in ts] == [True, False, True]
    assert np.allclose(ts[0].color, ts[2].color) and not np.allclose(ts[0].color, ts[1].color)
    assert census(ts[1])["boundary"] > 0 and census(ts[2])["boundary"] == 0
    # Colour functions of the triangle midpoints.
    t = misc3d.contour3d(ball, 4, x, x, x, engine="none",
                         color=lambda x, y, z: np.where(z > 0, "red", "green"))
    assert t.color.shape == (len(t), 4)


def test_compute_contour3d_returns_corner_rows():
    x = np.linspace(-2, 2, 20)
    v = ball(*np.meshgrid(x, x, x, indexing="ij"))
    c = misc3d.compute_contour3d(v, v.max(), 4, x, x, x)
    assert c.shape == (3 * 3308, 3) and c.dtype == np.float64
    t = misc3d.contour3d(v, 4, x, x, x, engine="none")
    assert np.allclose(c, t.vertices[t.faces].reshape(-1, 3))
    assert misc3d.computeContour3d is misc3d.compute_contour3d
    with pytest.raises(ValueError, match="level"):
        misc3d.compute_contour3d(v)


def test_bad_input_names_the_argument():
    x = np.linspace(-2, 2, 10)
    v = np.zeros((10, 10, 10))
    with pytest.raises(ValueError, match="^f:.*shape"):
        misc3d.contour3d(lambda x, y, z: np.zeros(5), 0, x, x, x, engine="none")
    with pytest.raises(ValueError, match="^x:.*increasing"):
        misc3d.contour3d(v, 0, x[::-1], x, x, engine="none")
    with pytest.raises(ValueError, match="^y:.*10"):
        misc3d.contour3d(v, 0, x, x[:5], x, engine="none")
    with pytest.raises(ValueError, match="^mask:.*shape"):
        misc3d.contour3d(v, 0, mask=np.ones((10, 10, 9), bool), engine="none")
    with pytest.raises(ValueError, match="^f:.*3D"):
        misc3d.contour3d(np.zeros((4, 4)), 0, engine="none")
    with pytest.raises(TypeError, match="^f:.*complex"):
        misc3d.contour3d(v.astype(complex), 0, engine="none")
    with pytest.raises(ValueError, match="^level"):
        misc3d.contour3d(v, np.nan, engine="none")
    with pytest.raises(ValueError, match="^engine"):
        misc3d.contour3d(v, 0, engine="nope")
    with pytest.raises(ValueError, match="z:"):
        misc3d.contour3d(ball, 0, x, x, engine="none")
    with pytest.raises(ValueError, match="^z:"):
        native.contour3d_mesh(v, 0.0, x, x, x[:3])
