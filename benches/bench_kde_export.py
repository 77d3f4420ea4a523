"""Benchmarks: kde3d against numpy (the same estimator via einsum/BLAS) and export_scene
against trimesh's exporters, measured in one run. Run: ``python benches/bench_kde_export.py``
(well under a minute)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

import misc3d


def best(f, reps: int = 3) -> float:
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def numpy_kde(x, y, z, h, n):
    def phi(g, d, s):
        return np.exp(-0.5 * ((g[:, None] - d[None, :]) / s) ** 2) / (s * np.sqrt(2 * np.pi))

    gs = [np.linspace(a.min(), a.max(), n) for a in (x, y, z)]
    ax, ay, az = (phi(g, a, s) for g, a, s in zip(gs, (x, y, z), h))
    return np.einsum("il,jl,kl->ijk", ax, ay, az, optimize=True) / len(x)


def main() -> None:
    q = misc3d.datasets.quakes()
    x, y, z = q["long"], q["lat"], -q["depth"]
    h = [misc3d._kde.bandwidth_nrd(a) / 6 for a in (x, y, z)]
    for n in (40, 80):
        a = best(lambda n=n: misc3d.kde3d(x, y, z, n=n))
        b = best(lambda n=n: numpy_kde(x, y, z, h, n))
        print(
            f"kde3d quakes n={n}: misc3d {a * 1e3:7.1f} ms, numpy einsum {b * 1e3:7.1f} ms, ratio {b / a:5.2f}x"
        )

    rng = np.random.default_rng(0)
    t = misc3d.points_tetrahedra(*rng.normal(size=(3, 50_000)), color="steelblue")
    tm = trimesh.Trimesh(t.vertices, t.faces, process=False)
    tm.visual.face_colors = [70, 130, 180, 255]
    with tempfile.TemporaryDirectory() as d:
        for ext in ("ply", "stl", "obj", "glb", "off"):
            a = best(lambda ext=ext: misc3d.export_scene(t, Path(d) / f"m.{ext}"))
            b = best(lambda ext=ext: tm.export(str(Path(d) / f"t.{ext}")))
            print(
                f"export {len(t)} triangles .{ext}: misc3d {a * 1e3:7.1f} ms, trimesh {b * 1e3:7.1f} ms, ratio {b / a:5.2f}x"
            )


if __name__ == "__main__":
    main()
