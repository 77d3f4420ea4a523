"""Benchmark of contour3d on chunked volumes (issue 31): a zarr store on local disk, a
LocalCluster of worker processes with a memory limit, against contour3d of the volume read
whole and the naive ``map_blocks(skimage.measure.marching_cubes)`` recipe.

Usage::

    python benches/dask_bench.py smooth --n 1024 --chunk 256 --dir /work/bench31
    python benches/dask_bench.py noise --n 1024 --nz 640 --chunk 256 --dir /work/bench31 --memory-limit 6GiB

``smooth``: writes the gyroid ``sin x cos y + sin y cos z + sin z cos x`` over ``[0, 8π]³`` as a
float32 zarr store (once; reused), then times, each on a fresh cluster of ``--workers``
single-threaded worker processes (``memory_limit`` set):

- ``in-memory``: ``zarr`` read whole into RAM (timed apart) + ``contour3d`` (two threads);
- ``dask``: ``contour3d(zarr_array)`` gathered on the client (zarr reads included);
- ``dask out=``: the same written to a zarr mesh store by the workers;
- ``naive``: ``da.from_zarr(...).to_delayed()`` + ``skimage.measure.marching_cubes`` per block,
  vertices shifted by the block's origin, concatenated (the recipe users write);

and the edge census of each mesh (after welding the naive mesh's coincident vertices): the
seam defects are the boundary and non-manifold edges beyond the in-memory mesh's.

``noise``: white noise (dask's random generator, per chunk, on the workers) written with
``out=`` only: a mesh larger than the workers' memory limits; reports time, the store's size,
each worker's peak RSS and the client's, then deletes the store.

Peak RSS: each worker's ``VmHWM`` (peak resident set) at the end of the run, reset when its
cluster starts (``/proc/self/clear_refs``: a forked worker inherits its parent's peak); the
client's likewise, reset at the same time (so it includes the gathered mesh for ``dask``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import threading
import time

import numpy as np


def reset_peak() -> None:
    """Resets this process's peak RSS (VmHWM): a forked worker starts with its parent's."""
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")


def rss_gib() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 2**20
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def worker_rss(client) -> list[float]:
    return sorted(client.run(rss_gib).values())


def fresh_cluster(workers: int, memory_limit: str):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, memory_limit=memory_limit, dashboard_address=None
    )
    client = Client(cluster)
    # imported before the clock starts (the in-memory run has them already)
    client.run(lambda: [__import__(m) for m in ("misc3d", "zarr", "dask.array", "skimage.measure")] and None)
    client.run(reset_peak)
    reset_peak()
    return cluster, client


def make_gyroid(path: str, n: int, chunk: int) -> None:
    import dask.array as da

    if os.path.exists(os.path.join(path, "zarr.json")):
        return
    g = np.linspace(0, 8 * np.pi, n, dtype=np.float64)

    def block(block_info=None):
        loc = block_info[None]["array-location"]
        x, y, z = (g[a:b] for a, b in loc)
        x, y, z = np.meshgrid(x, y, z, indexing="ij", sparse=True)
        return (np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)).astype(np.float32)

    vol = da.map_blocks(block, chunks=((chunk,) * (n // chunk),) * 3, dtype=np.float32)
    t = time.perf_counter()
    vol.to_zarr(path, overwrite=True)
    print(f"wrote {path} ({n}^3 float32, chunks {chunk}^3) in {time.perf_counter() - t:.1f} s", flush=True)


def census(v: np.ndarray, f: np.ndarray) -> dict:
    import misc3d

    # weld coincident vertices (the naive recipe repeats its seam vertices per block)
    b = np.ascontiguousarray(v, dtype=np.float32).view(np.uint32)
    order = np.lexsort((b[:, 2], b[:, 1], b[:, 0]))
    sb = b[order]
    new = np.ones(len(sb), dtype=bool)
    new[1:] = np.any(sb[1:] != sb[:-1], axis=1)
    inv = np.empty(len(v), dtype=np.int64)
    inv[order] = np.cumsum(new) - 1
    ff = inv[f].astype(np.int32)
    keep = (ff[:, 0] != ff[:, 1]) & (ff[:, 1] != ff[:, 2]) & (ff[:, 0] != ff[:, 2])
    t = misc3d.Triangles3D(np.zeros((inv.max() + 1, 3), np.float32), ff[keep])
    c = t.edge_census()
    return {k: int(c[k]) for k in ("boundary", "nonmanifold", "duplicate_faces", "faces")}


def naive_recipe(path: str, level: float) -> tuple[np.ndarray, np.ndarray]:
    import dask
    import dask.array as da
    from skimage.measure import marching_cubes

    vol = da.from_zarr(path)
    starts = [np.concatenate([[0], np.cumsum(c)[:-1]]) for c in vol.chunks]

    def mc(block, origin):
        if not (block.min() < level < block.max()):
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int64)
        v, f, _, _ = marching_cubes(block, level)
        return (v + origin).astype(np.float32), f.astype(np.int64)

    parts = []
    blocks = vol.to_delayed()
    for idx in np.ndindex(blocks.shape):
        origin = np.array([starts[a][idx[a]] for a in range(3)], dtype=np.float32)
        parts.append(dask.delayed(mc)(blocks[idx], origin))
    parts = dask.compute(*parts)
    vs, fs, off = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(f + off)
        off += len(v)
    return np.concatenate(vs), np.concatenate(fs)


def run_smooth(a) -> dict:
    import dask.array as da  # noqa: F401
    import zarr

    import misc3d

    path = os.path.join(a.dir, f"gyroid{a.n}_{a.chunk}.zarr")
    make_gyroid(path, a.n, a.chunk)
    level = 0.0
    out: dict = {"n": a.n, "chunk": a.chunk, "workers": a.workers, "memory_limit": a.memory_limit, "field": "gyroid [0, 8pi]^3, level 0"}
    # in memory: read whole, then contour3d on all threads
    t = time.perf_counter()
    vol = np.asarray(zarr.open_array(path, mode="r")[...])
    out["read_whole_s"] = time.perf_counter() - t
    t = time.perf_counter()
    ref = misc3d.contour3d(vol, level, engine="none")
    out["in_memory_contour_s"] = time.perf_counter() - t
    out["triangles"] = len(ref.faces)
    out["vertices"] = len(ref.vertices)
    print(json.dumps(out), flush=True)
    ref_c = census(ref.vertices, ref.faces) if a.census else None
    del vol
    for what in ("dask", "dask_out", "naive"):
        if what == "naive" and a.skip_naive:
            continue
        cluster, client = fresh_cluster(a.workers, a.memory_limit)
        try:
            t = time.perf_counter()
            if what == "dask":
                # the client's assembly of the gathered shares, timed apart
                from misc3d import _dask

                assemble = _dask._assemble

                def timed(*args, _f=assemble):
                    t0 = time.perf_counter()
                    try:
                        return _f(*args)
                    finally:
                        out["dask_client_assemble_s"] = time.perf_counter() - t0

                _dask._assemble = timed
                try:
                    m = misc3d.contour3d(zarr.open_array(path, mode="r"), level, engine="none")
                finally:
                    _dask._assemble = assemble
                v, f = m.vertices, m.faces
            elif what == "dask_out":
                mp = os.path.join(a.dir, "mesh_out.zarr")
                s = misc3d.contour3d(zarr.open_array(path, mode="r"), level, out=mp)
                v, f = None, None
                out["dask_out_store_gib"] = dir_gib(mp)
            else:
                v, f = naive_recipe(path, level)
            out[f"{what}_s"] = time.perf_counter() - t
            out[f"{what}_worker_peak_rss_gib"] = worker_rss(client)
            out[f"{what}_client_peak_rss_gib"] = rss_gib()
        finally:
            client.close()
            cluster.close()
        if what == "dask":
            out["dask_triangles"] = len(f)
            out["dask_equals_in_memory"] = bool(equal_canon(m, ref))
            if a.census:
                out["dask_census"] = census(v, f)
        if what == "dask_out":
            out["dask_out_equals_dask"] = bool(s.n_faces == out["dask_triangles"])
            shutil.rmtree(mp, ignore_errors=True)
        if what == "naive":
            out["naive_triangles"] = len(f)
            if a.census:
                out["naive_census"] = census(v, f)
        print(json.dumps(out), flush=True)
    if ref_c is not None:
        out["in_memory_census"] = ref_c
    out["client_peak_rss_gib"] = rss_gib()
    return out


def equal_canon(a, b) -> bool:
    def canon(t):
        v = np.ascontiguousarray(t.vertices)
        n = np.ascontiguousarray(t.normals)
        rows = np.concatenate([v.view(np.uint32), n.view(np.uint32)], axis=1)
        rows = rows[np.lexsort(rows.T[::-1])]
        corners = np.ascontiguousarray(v.view(np.uint32)[t.faces]).view("V12")[..., 0]
        tris = np.sort(np.ascontiguousarray(np.sort(corners, axis=1)).view("V36")[:, 0])
        return rows, tris

    (ra, ta), (rb, tb) = canon(a), canon(b)
    return ra.shape == rb.shape and ta.shape == tb.shape and bool(np.array_equal(ra, rb) and np.array_equal(ta, tb))


def dir_gib(p: str) -> float:
    total = 0
    for root, _, files in os.walk(p):
        total += sum(os.path.getsize(os.path.join(root, f)) for f in files)
    return total / 2**30


def run_noise(a) -> dict:
    import dask.array as da

    import misc3d

    out: dict = {"n": a.n, "chunk": a.chunk, "workers": a.workers, "memory_limit": a.memory_limit, "field": "white noise N(0,1) float32, level 0.1"}
    mp = os.path.join(a.dir, "noise_mesh.zarr")
    cluster, client = fresh_cluster(a.workers, a.memory_limit)
    try:
        shape = (a.n, a.n, a.nz or a.n)
        out["shape"] = list(shape)
        vol = da.random.default_rng(31).standard_normal(shape, chunks=a.chunk, dtype=np.float32)
        # the store's size on disk, sampled every 5 s while it is written
        peak = [0.0]
        stop = threading.Event()

        def sample() -> None:
            while not stop.wait(5.0):
                if os.path.isdir(mp):
                    try:
                        peak[0] = max(peak[0], dir_gib(mp))
                    except OSError:  # a file deleted while it was counted
                        pass

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        t = time.perf_counter()
        try:
            s = misc3d.contour3d(vol, 0.1, out=mp)
        finally:
            stop.set()
            sampler.join()
        out["out_s"] = time.perf_counter() - t
        out["store_peak_disk_gib"] = peak[0]
        out["worker_peak_rss_gib"] = worker_rss(client)
    finally:
        client.close()
        cluster.close()
    out["triangles"] = s.n_faces
    out["vertices"] = s.n_vertices
    out["mesh_bytes_uncompressed_gib"] = (24 * s.n_vertices + 12 * s.n_faces) / 2**30
    out["store_gib"] = dir_gib(mp)
    out["client_peak_rss_gib"] = rss_gib()
    shutil.rmtree(mp, ignore_errors=True)
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["smooth", "noise"])
    p.add_argument("--n", type=int, default=256)
    p.add_argument("--chunk", type=int, default=128)
    p.add_argument("--nz", type=int, default=None, help="noise: points along the last axis (default: --n)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--memory-limit", default="6GiB")
    p.add_argument("--dir", default="/tmp/misc3d_bench")
    p.add_argument("--skip-naive", action="store_true")
    p.add_argument("--census", action="store_true")
    p.add_argument("--json", default=None)
    a = p.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    r = run_smooth(a) if a.what == "smooth" else run_noise(a)
    print(json.dumps(r, indent=1))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(r, fh, indent=1)


if __name__ == "__main__":
    main()
