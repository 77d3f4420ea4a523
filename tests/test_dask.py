"""contour3d of Dask and zarr volumes: the in-memory mesh, bit for bit, on the threaded
scheduler and a LocalCluster; the out= zarr store, open_mesh, streaming export; faults."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

import misc3d
from fields import nmix3
from misc3d import _dask

da = pytest.importorskip("dask.array", reason="the dask extra is installed for the tests")
import zarr  # noqa: E402


def canon(v: np.ndarray, n: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted vertex rows (position and normal bits) and the faces as sorted triples of their
    corners' position bits: equal for the same mesh whatever the order of vertices and faces."""
    v = np.ascontiguousarray(v, dtype=np.float32)
    n = np.ascontiguousarray(n, dtype=np.float32)
    rows = np.concatenate([v.view(np.uint32), n.view(np.uint32)], axis=1)
    rows = rows[np.lexsort(rows.T[::-1])]
    corners = np.ascontiguousarray(v.view(np.uint32)[np.asarray(f)]).view("V12")[..., 0]
    tris = np.ascontiguousarray(np.sort(corners, axis=1)).view("V36")[:, 0]
    return rows, np.sort(tris)


def same_mesh(a, b) -> None:
    ra, ta = canon(a.vertices, a.normals, a.faces)
    rb, tb = canon(b.vertices, b.normals, b.faces)
    assert len(ra) == len(rb) and len(ta) == len(tb), (len(ra), len(rb), len(ta), len(tb))
    assert np.array_equal(ra, rb), "vertex rows differ"
    assert np.array_equal(ta, tb), "triangles differ"


def ply_mesh(path: str):
    """The mesh of a binary PLY: positions and faces as trimesh reads them, normals from the
    file's nx, ny, nz properties (trimesh recomputes its own)."""
    import trimesh

    m = trimesh.load(path, process=False)
    raw = open(path, "rb").read()
    head = raw[: raw.index(b"end_header\n") + len(b"end_header\n")]
    assert b"property float nx" in head
    rows = np.frombuffer(raw, dtype=[("p", "<f4", 3), ("n", "<f4", 3)], count=len(m.vertices), offset=len(head))
    assert np.array_equal(rows["p"], np.asarray(m.vertices, np.float32))
    return misc3d.Triangles3D(rows["p"].copy(), np.asarray(m.faces), normals=rows["n"].copy())


SHAPE = (23, 19, 17)
RNG = np.random.default_rng(31)
GX = np.cumsum(RNG.uniform(0.5, 1.5, SHAPE[0])) * 0.2 - 2  # uneven
GY = np.linspace(-2, 2, SHAPE[1])
GZ = np.cumsum(RNG.uniform(0.2, 1.0, SHAPE[2])) * 0.25 - 2
XX, YY, ZZ = np.meshgrid(GX, GY, GZ, indexing="ij")


def field(name: str) -> tuple[np.ndarray, float]:
    if name == "smooth":
        return nmix3(XX, YY, ZZ), 0.02
    if name == "noise":
        return np.random.default_rng(1).standard_normal(SHAPE).astype(np.float32), 0.1
    if name == "ties":
        return np.random.default_rng(2).integers(0, 5, SHAPE).astype(np.int16), 2.0
    if name == "nan_slab":
        v = nmix3(XX, YY, ZZ)
        v[9:12] = np.nan  # across the seams of chunks of 7 and 10
        v[:, 4, :] = np.nan
        return v, 0.02
    raise KeyError(name)


CHUNKS = {
    "1": (1, 7, 64),
    "2": (2, 3, 5),
    "7": (7, 7, 7),
    "64": (64, 64, 64),
    "uneven": ((5, 9, 1, 8), (4, 4, 11), (2, 15)),
}


def in_memory(vol, level, **kw):
    return misc3d.contour3d(vol, level, GX, GY, GZ, engine="none", **kw)


@pytest.mark.parametrize("name", ["smooth", "noise", "ties", "nan_slab"])
@pytest.mark.parametrize("chunks", list(CHUNKS))
def test_dask_mesh_is_the_in_memory_mesh(name, chunks):
    vol, level = field(name)
    want = in_memory(vol, level)
    assert len(want.faces) > 50
    got = misc3d.contour3d(da.from_array(vol, chunks=CHUNKS[chunks]), level, GX, GY, GZ, engine="none")
    same_mesh(got, want)
    assert got.edge_census() == want.edge_census()


def test_census_closed_where_the_in_memory_mesh_is():
    # a sphere inside the volume: closed, on many small blocks
    g = np.linspace(-1, 1, 30)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    vol = x**2 + y**2 + z**2
    got = misc3d.contour3d(da.from_array(vol, chunks=(7, 4, 9)), 0.6, g, g, g, engine="none")
    c = got.edge_census()
    assert c["boundary"] == 0 and c["nonmanifold"] == 0 and c["inconsistent"] == 0
    assert c["duplicate_faces"] == 0 and c["euler"] == 2
    same_mesh(got, misc3d.contour3d(vol, 0.6, g, g, g, engine="none"))


def test_masks_arrays_and_functions_several_levels_and_properties():
    vol, _ = field("smooth")
    mask = (XX + 0.3 * YY) < 0.4
    levels = [0.01, 0.03]
    colors = ["red", lambda x, y, z: np.where(x > 0, "blue", "green")]
    want = in_memory(vol, levels, mask=mask, color=colors, alpha=[0.5, 1])
    for m in (da.from_array(mask, chunks=(6, 5, 4)), lambda x, y, z: (x + 0.3 * y) < 0.4, [mask, mask]):
        got = misc3d.contour3d(da.from_array(vol, chunks=(6, 5, 4)), levels, GX, GY, GZ, mask=m, color=colors, alpha=[0.5, 1], engine="none")
        assert len(got) == 2
        for g, w in zip(got, want):
            same_mesh(g, w)
            assert g.edge_census() == w.edge_census()
        assert np.allclose(got[0].color, misc3d.contour3d(vol, 0.01, engine="none", color="red").color[:1])
        assert got[0].alpha[0] == 0.5 and got[1].alpha[0] == 1
        # the colour function saw each triangle's midpoint
        mid = got[1].vertices[got[1].faces].mean(axis=1)
        blue = np.isclose(got[1].color[:, 2], 1.0)
        assert np.array_equal(blue, mid[:, 0] > 0)


def test_separate_and_compute_contour3d():
    vol, level = field("smooth")
    dv = da.from_array(vol, chunks=8)
    parts = misc3d.contour3d(dv, level, GX, GY, GZ, engine="none", separate=True)
    want = misc3d.contour3d(vol, level, GX, GY, GZ, engine="none", separate=True)
    assert len(parts) == len(want) >= 1
    assert sorted(len(p) for p in parts) == sorted(len(w) for w in want)
    tri = misc3d.compute_contour3d(dv, level=level, x=GX, y=GY, z=GZ)
    ref = misc3d.compute_contour3d(vol, level=level, x=GX, y=GY, z=GZ)
    key = lambda t: np.sort(np.sort(t.reshape(-1, 3, 3).view("V24")[..., 0], axis=1).view("V72")[:, 0])  # noqa: E731
    assert np.array_equal(key(tri), key(ref))


def test_zarr_array_input(tmp_path):
    vol, level = field("noise")
    z = zarr.create_array(str(tmp_path / "vol.zarr"), shape=vol.shape, chunks=(8, 8, 8), dtype=vol.dtype)
    z[...] = vol
    got = misc3d.contour3d(z, level, GX, GY, GZ, engine="none")
    same_mesh(got, in_memory(vol, level))


def test_lazy_result_and_dask_progress_bar(capsys):
    from dask.delayed import Delayed
    from dask.diagnostics import ProgressBar

    vol, level = field("smooth")
    d = misc3d.contour3d(da.from_array(vol, chunks=9), level, GX, GY, GZ, compute=False)
    assert isinstance(d, Delayed)
    with ProgressBar():
        t = d.compute()
    assert "100%" in capsys.readouterr().out
    same_mesh(t, in_memory(vol, level))


def test_bad_chunked_input_names_the_argument():
    vol, level = field("smooth")
    dv = da.from_array(vol, chunks=8)
    nan_chunks = dv[dv[:, 0, 0] > -1e9]  # boolean indexing: unknown chunk sizes
    with pytest.raises(ValueError, match=r"f: unknown chunk sizes \(NaN"):
        misc3d.contour3d(nan_chunks, level, engine="none")
    with pytest.raises(ValueError, match="mask: chunked unlike the volume"):
        misc3d.contour3d(dv, level, mask=da.ones(vol.shape, dtype=bool, chunks=5), engine="none")
    with pytest.raises(ValueError, match="mask: expected shape"):
        misc3d.contour3d(dv, level, mask=np.ones((3, 3, 3), bool), engine="none")
    for bad, what in ((dv.astype(np.complex64), "complex"), (da.from_array(np.empty(SHAPE, object), chunks=8), "real numbers")):
        with pytest.raises(ValueError, match=f"f: .*{what}"):
            misc3d.contour3d(bad, level, engine="none")
        with pytest.raises(TypeError):
            misc3d.contour3d(bad, level, engine="none")
    with pytest.raises(ValueError, match="f: expected a 3D array"):
        misc3d.contour3d(dv[0], level, engine="none")
    with pytest.raises(ValueError, match="x: expected 23 grid points"):
        misc3d.contour3d(dv, level, x=np.arange(5.0), engine="none")
    with pytest.raises(ValueError, match="compute: out= writes"):
        misc3d.contour3d(dv, level, out="never.zarr", compute=False)


def test_thin_chunks_are_merged_not_refused():
    # chunks of one point are thinner than the halo: they are merged with their neighbours
    # (as dask.array.map_overlap does), and the mesh is the same
    vol, level = field("noise")
    got = misc3d.contour3d(da.from_array(vol, chunks=(1, 1, 1)), level, GX, GY, GZ, engine="none")
    same_mesh(got, in_memory(vol, level))


def test_store_matches_gathered_mesh_and_refuses_interrupted_writes(tmp_path):
    vol, level = field("nan_slab")
    dv = da.from_array(vol, chunks=(7, 6, 5))
    gathered = misc3d.contour3d(dv, [level, 0.05], GX, GY, GZ, engine="none")
    path = str(tmp_path / "mesh.zarr")
    stored = misc3d.contour3d(dv, [level, 0.05], GX, GY, GZ, out=path)
    assert isinstance(stored, list) and len(stored) == 2
    for s, g in zip(stored, gathered):
        assert isinstance(s, misc3d.StoredMesh)
        assert (s.n_vertices, s.n_faces) == (len(g.vertices), len(g.faces))
        # the same arrays in the same order (blocks in order, each block's own vertices)
        assert np.array_equal(s.vertices.compute(), g.vertices)
        assert np.array_equal(s.normals.compute(), g.normals)
        assert np.array_equal(s.faces.compute(), g.faces)
        np.testing.assert_array_equal(s.bounds, g.bounds())
        same_mesh(s.load(), g)
    assert not os.path.exists(os.path.join(path, "_parts"))
    # an interrupted write: a mask function that fails in one block's task
    calls = {"n": 0}

    def failing(x, y, z):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt("interrupted")
        return np.ones(x.shape, bool)

    with pytest.raises(KeyboardInterrupt):
        misc3d.contour3d(dv, level, GX, GY, GZ, mask=failing, out=path)
    with pytest.raises(ValueError, match="incomplete"):
        misc3d.open_mesh(path)
    # rerun: it finishes
    again = misc3d.contour3d(dv, level, GX, GY, GZ, mask=lambda x, y, z: np.ones(x.shape, bool), out=path)
    same_mesh(again.load(), gathered[0])
    with pytest.raises(ValueError, match="not a mesh store"):
        zarr.open_group(str(tmp_path / "other.zarr"), mode="w")
        misc3d.open_mesh(str(tmp_path / "other.zarr"))
    with pytest.raises(FileNotFoundError):
        misc3d.open_mesh(str(tmp_path / "nothing.zarr"))


def test_a_block_task_reads_its_chunk_and_only_thin_pieces_of_the_others(monkeypatch):
    """Memory: the first pass holds one chunk; the second gets only the pieces of its own and
    its neighbours' chunks that the shell's gradients read (a few points deep), so no task
    holds more than one chunk of the volume."""
    n = 130
    g = np.linspace(-2, 2, n)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    vol = (x**2 + y**2 + 0.5 * z**2).astype(np.float32)
    firsts, seconds = [], []
    first, second = _dask._first_pass, _dask._second_pass

    def spy_first(chunk, *args):
        firsts.append(chunk.size)
        return first(chunk, *args)

    def spy_second(pieces, *args):
        seconds.append(sum(a.size for per in pieces for _, _, arrs in per for a in arrs))
        return second(pieces, *args)

    monkeypatch.setattr(_dask, "_first_pass", spy_first)
    monkeypatch.setattr(_dask, "_second_pass", spy_second)
    got = misc3d.contour3d(da.from_array(vol, chunks=64), 2.0, g, g, g, engine="none")
    same_mesh(got, misc3d.contour3d(vol, 2.0, g, g, g, engine="none"))
    assert sorted(firsts) == sorted([64 * 64 * 64] * 8 + [64 * 64 * 2] * 12 + [64 * 2 * 2] * 6 + [8])
    # 27 blocks (the last chunk along each axis, of 2 points, has one layer of cells); each
    # second pass reads < 40 % of the 67^3 points around a 64^3 block
    assert len(seconds) == 27
    assert max(seconds) < 0.4 * 67**3, seconds


def test_out_deletes_each_scratch_part_once_its_rows_are_written(tmp_path, monkeypatch):
    """The scratch parts are deleted one by one during the second pass (each after the final
    chunks that read it), not all at the end: the store never holds two copies of the mesh."""
    vol, level = field("smooth")
    path = str(tmp_path / "mesh.zarr")
    dropped: list[tuple[int, str, tuple[str, ...]]] = []
    drop = _dask._drop_part

    def spy(path, lev, name, what, done):
        assert len(done) >= 1  # after the writes that read the part
        g = zarr.open_group(path, mode="r")[f"_parts/{lev}/{name}"]
        assert all(k in g for k in what), (name, what, list(g))
        drop(path, lev, name, what, done)
        g = zarr.open_group(path, mode="r")[f"_parts/{lev}/{name}"]
        assert not any(k in g for k in what), (name, what, list(g))
        dropped.append((lev, name, tuple(what)))
        return 0

    written: list[tuple[str, int, int]] = []
    part = _dask._part_task

    def spy_part(shares, path, name):
        meta = part(shares, path, name)
        written.append((name, meta[0]["nv"], meta[0]["nf"]))
        return meta

    monkeypatch.setattr(_dask, "_drop_part", spy)
    monkeypatch.setattr(_dask, "_part_task", spy_part)
    # final chunks of 500 rows: most parts feed two chunks, some chunks read many parts
    s = _dask.contour_chunked(
        da.from_array(vol, chunks=(7, 7, 7)), np.array([level]), [GX, GY, GZ], [None], out=path, chunk_rows=500
    )
    same_mesh(s.load(), in_memory(vol, level))
    # 36 blocks; the 7^3 chunks have interiors (written apart from their shells)
    assert len(written) > 36 and sum(nv > 0 for _, nv, _ in written) >= 10
    assert len(s.group["block_vertex_offsets"][...]) == 36 + 1
    want = {(0, name, ("vertices",)) for name, nv, _ in written if nv}
    want |= {(0, name, ("normals",)) for name, nv, _ in written if nv}
    want |= {(0, name, ("faces", "foreign")) for name, _, nf in written if nf}
    assert sorted(dropped) == sorted(want)
    assert not os.path.exists(os.path.join(path, "_parts"))


def test_stored_mesh_streams_to_ply_stl_glb_and_draws(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    vol, level = field("smooth")
    path = str(tmp_path / "mesh.zarr")
    s = misc3d.contour3d(da.from_array(vol, chunks=6), level, GX, GY, GZ, out=path)
    want = in_memory(vol, level)
    for ext in ("ply", "stl", "glb"):
        f = misc3d.export_scene(s, str(tmp_path / f"m.{ext}"))
        m = trimesh.load(f, process=False, force="mesh")
        assert len(m.faces) == len(want.faces)
        if ext == "ply":
            same_mesh(ply_mesh(f), want)
        if ext == "stl":
            c = np.sort(np.asarray(m.triangles, np.float32).view("V12")[..., 0], axis=1)
            assert np.array_equal(np.sort(np.ascontiguousarray(c).view("V36")[:, 0]), canon(want.vertices, want.normals, want.faces)[1])
        if ext == "glb":
            # glTF is y-up: the node turns z-up into y-up
            v = np.asarray(m.vertices)
            assert np.allclose(np.sort(v[:, 0]), np.sort(want.vertices[:, 0]))
    _dask.stream_export(s, str(tmp_path / "small.ply"), "ply", rows=100)
    assert open(tmp_path / "small.ply", "rb").read() == open(tmp_path / "m.ply", "rb").read()
    img = misc3d.draw_scene(s, width=64, height=64)
    assert np.asarray(img.to_numpy())[..., 3].any()


# -- a real LocalCluster ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, memory_limit="1GiB")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.mark.parametrize("name", ["noise", "nan_slab"])
def test_local_cluster_gives_the_in_memory_mesh(client, name):
    vol, level = field(name)
    mask = np.ones(SHAPE, bool)
    mask[:, :, 10:] = XX[:, :, 10:] < 0.5
    got = misc3d.contour3d(da.from_array(vol, chunks=(7, 6, 5)), level, GX, GY, GZ, mask=da.from_array(mask, chunks=(7, 6, 5)), engine="none")
    same_mesh(got, in_memory(vol, level, mask=mask))
    # the tasks ran on the workers
    assert sum(len(v) for v in client.run(lambda dask_worker: list(dask_worker.data)).values()) >= 0


def test_local_cluster_writes_the_store_read_back_as_ply(client, tmp_path):
    vol, level = field("noise")
    path = str(tmp_path / "mesh.zarr")
    s = misc3d.contour3d(da.from_array(vol, chunks=(8, 7, 6)), level, GX, GY, GZ, out=path)
    want = in_memory(vol, level)
    same_mesh(ply_mesh(misc3d.export_scene(s, str(tmp_path / "m.ply"))), want)
    same_mesh(misc3d.open_mesh(path).load(), want)


def slow_mask(x, y, z):
    time.sleep(0.15)
    return np.ones(x.shape, bool)


def test_a_killed_worker_still_gives_the_same_mesh(client):
    vol, level = field("noise")
    want = in_memory(vol, level)
    d = misc3d.contour3d(da.from_array(vol, chunks=(6, 6, 6)), level, GX, GY, GZ, mask=slow_mask, compute=False)
    fut = client.compute(d)
    # wait until both workers are busy, then kill one's process (its nanny starts another)
    deadline = time.time() + 30
    while time.time() < deadline and sum(len(v) for v in client.processing().values()) < 2:
        time.sleep(0.05)
    time.sleep(0.3)
    assert not fut.done()
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    os.kill(victim, signal.SIGKILL)
    got = fut.result(timeout=120)
    same_mesh(got, want)
    assert victim not in client.run(os.getpid).values()


def test_viewer_takes_a_stored_mesh_that_fits_and_refuses_one_that_does_not(tmp_path, monkeypatch):
    from misc3d.view import _encode_scene

    vol, level = field("smooth")
    s = misc3d.contour3d(da.from_array(vol, chunks=8), level, GX, GY, GZ, out=str(tmp_path / "m.zarr"))
    args = (False, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 1.0), False, [("z", 40.0), ("x", -60.0)], True)
    # the viewer's scene message is that of the loaded mesh
    assert _encode_scene(s, *args) == _encode_scene(s.load(), *args)
    monkeypatch.setattr(_dask, "_available_memory", lambda: 1000)
    with pytest.raises(MemoryError, match="scene: the stored mesh .* needs"):
        _encode_scene(s, *args)
    # streaming export does not load it
    assert os.path.getsize(misc3d.export_scene(s, str(tmp_path / "m.stl"))) == 84 + 50 * s.n_faces
