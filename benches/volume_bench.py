"""Benchmark of the volume paths (issue 6): slices3d's per-change work and image3d's selection.

Usage: ``python benches/volume_bench.py [--big]``. Without ``--big`` it uses 256³ float32 and a
128×128×64×50 4D series (this shared 2-core machine); ``--big`` runs the issue's sizes (512³
float32, 256×256×128×100 4D, 3.4 GB of memory). Figures are medians of repeated runs at moving
indices, so every run extracts fresh slices.

- ``slices3d standard``: a whole three-plane picture (three slices extracted from the volume in
  its own memory order, coloured, composited with title and text at 640 px), the upper bound of
  what the viewer panel does when a slider moves (it re-extracts only the changed plane).
- ``image3d``: selecting, binning and colouring the points (``engine="none"``), the CPU part of a
  frame that changes ``vlim``; drawing is the renderer's/viewer's.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

import misc3d


def median_ms(fn, reps=9):
    fn(0)
    ts = []
    for r in range(reps):
        t = time.perf_counter()
        fn(r + 1)
        ts.append((time.perf_counter() - t) * 1000)
    return statistics.median(ts)


def nmix3(n):
    x = np.linspace(-2, 2, n, dtype=np.float32)
    g = np.meshgrid(x, x, x, indexing="ij", sparse=True)

    def d(t, m):
        return np.exp(-0.5 * ((t - m) / 0.5) ** 2) / (0.5 * np.sqrt(2 * np.pi))

    return (0.4 * d(g[0], .5) * d(g[1], .5) * d(g[2], .5)
            + 0.3 * d(g[0], -.5) * d(g[1], -.5) * d(g[2], -.5)
            + 0.3 * d(g[0], .5) * d(g[1], -.75) * d(g[2], .5)).astype(np.float32)


def main(argv):
    big = "--big" in argv
    n3 = 512 if big else 256
    shape4 = (256, 256, 128, 100) if big else (128, 128, 64, 50)
    rng = np.random.default_rng(0)
    bench_3d(rng, n3)
    bench_4d(rng, shape4)
    bench_image3d()


def bench_3d(rng, n3):
    from misc3d import _misc3d

    v = rng.standard_normal((n3, n3, n3), dtype=np.float32)
    for name, arr in (("C", v), ("Fortran", np.asfortranarray(v))):
        for axis, plane in enumerate(("y-z", "x-z", "x-y")):
            ms = median_ms(lambda r, a=arr, ax=axis: _misc3d.volume_slice(a, ax, r * 37 % n3))
            print(f"one {plane} slice of {n3}^3 float32 {name} order (the panel's work per "
                  f"slider move, before colouring): {ms:.2f} ms")
    print(f"slices3d standard, {n3}^3 float32 C order:",
          f"{median_ms(lambda r: misc3d.slices3d(v, engine='standard', rlim1=(-3, 3), index=(r * 37 % n3, r * 11 % n3, r * 5 % n3))):.1f} ms per picture")
    vf = np.asfortranarray(v[: n3 // 2])
    print(f"slices3d standard, {n3 // 2}x{n3}x{n3} float32 Fortran order:",
          f"{median_ms(lambda r: misc3d.slices3d(vf, engine='standard', rlim1=(-3, 3), index=(r * 7 % (n3 // 2), r * 11 % n3, r * 5 % n3))):.1f} ms per picture")


def bench_4d(rng, shape4):
    v4 = rng.standard_normal(shape4, dtype=np.float32)
    print(f"slices3d standard, {shape4} float32 4D, moving t:",
          f"{median_ms(lambda r: misc3d.slices3d(v4, engine='standard', rlim1=(-3, 3), index=(10, 20, 30, r * 7 % shape4[3]))):.1f} ms per picture")


def bench_image3d():
    v50 = nmix3(50)
    print(f"image3d nmix3 50^3: {median_ms(lambda r: misc3d.image3d(v50, engine='none')):.2f} ms,",
          f"{len(misc3d.image3d(v50, engine='none'))} points")
    v256 = nmix3(256)
    lo = float(np.quantile(v256, 1 - 1_000_000 / v256.size))
    pts = misc3d.image3d(v256, vlim=(lo, float(v256.max())), engine="none")
    print(f"image3d 256^3, {len(pts)} points:",
          f"{median_ms(lambda r: misc3d.image3d(v256, vlim=(lo, float(v256.max())), engine='none'), reps=5):.1f} ms")
    print("image3d 256^3 default vlim (quantiles of 16.8M values):",
          f"{median_ms(lambda r: misc3d.image3d(v256, engine='none'), reps=3):.1f} ms")


if __name__ == "__main__":
    main(sys.argv)
