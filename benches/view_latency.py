"""Viewer latency from Python (offscreen, lavapipe): time from ``contour3d(..., engine="view")``
to the first frame (the call returns once the viewer has the scene; the first frame is the
first screenshot), for a 256³ nmix3 volume. Run: ``MISC3D_VIEW=offscreen python
benches/view_latency.py [n]``; results are recorded in ``benches/results/view.md``."""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MISC3D_VIEW", "offscreen")

import misc3d  # noqa: E402
from misc3d import view as mview  # noqa: E402


def nmix3(n: int) -> np.ndarray:
    g = np.linspace(-2, 2, n, dtype=np.float32)
    x, y, z = g[:, None, None], g[None, :, None], g[None, None, :]

    def d(t: np.ndarray, m: float, s: float = 0.5) -> np.ndarray:
        return np.exp(-((t - m) ** 2) / (2 * s * s)) / (s * np.sqrt(2 * np.pi))

    return (
        0.4 * d(x, 0.5) * d(y, 0.5) * d(z, 0.5)
        + 0.3 * d(x, -0.5) * d(y, -0.5) * d(z, -0.5)
        + 0.3 * d(x, 0.5) * d(y, -0.75) * d(z, 0.5)
    ).astype(np.float32)


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 256
    vol = nmix3(n)
    # warm start: one viewer process once, so that the numbers below are not the first
    # process start ever (page cache, shader cache)
    mview.Viewer().close()
    out = Path(tempfile.mkdtemp())
    for size in (512, 1024):
        t0 = time.perf_counter()
        v = misc3d.contour3d(vol, 0.05, engine="view", color="red")
        t1 = time.perf_counter()
        v.screenshot(out / "first.png", size, size)
        t2 = time.perf_counter()
        info = v.info()
        v.close()
        tris = len(misc3d.contour3d(vol, 0.05, engine="none").faces)
        print(
            f"| {n}³ | {tris} | {size}² | {1e3 * (t1 - t0):.0f} | {1e3 * (t2 - t0):.0f} | {info} |"
        )


if __name__ == "__main__":
    main()
