"""Large-volume check: contour a float32 memmap of a smooth field, read in place.

    python benches/mc_memmap.py NX NY NZ [--volume sphere|nmix3] [--dir /tmp]

Writes the volume slab by slab into a ``.npy`` memmap (never holding it in memory), drops it
from this process, then, in a fresh subprocess, opens it read-only with ``mmap_mode="r"``,
runs ``misc3d.contour3d(vol, level, engine="none")`` and reports the wall time, the mesh size
and the peak resident memory (VmHWM; it includes the pages of the mapped file that were
touched, which the kernel may drop again under pressure, and the output mesh).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np


def write(path: str, shape: tuple[int, int, int], volume: str) -> float:
    nx, ny, nz = shape
    mm = np.lib.format.open_memmap(path, mode="w+", dtype=np.float32, shape=shape)
    y = np.linspace(-2, 2, ny)[:, None]
    z = np.linspace(-2, 2, nz)[None, :]
    for i, x in enumerate(np.linspace(-2, 2, nx)):
        if volume == "sphere":
            mm[i] = x * x + y * y + z * z
        else:
            def g(a, m, s=0.5):
                return np.exp(-0.5 * ((a - m) / s) ** 2) / (s * math.sqrt(2 * math.pi))
            m = 0.5
            mm[i] = (0.4 * g(x, m) * g(y, m) * g(z, m) + 0.3 * g(x, -m) * g(y, -m) * g(z, -m)
                     + 0.3 * g(x, m) * g(y, -1.5 * m) * g(z, m))
    mm.flush()
    del mm
    return 4.0 if volume == "sphere" else 0.1


def child(path: str, level: float) -> None:
    import misc3d

    vol = np.load(path, mmap_mode="r")
    t0 = time.perf_counter()
    m = misc3d.contour3d(vol, level, engine="none")
    dt = time.perf_counter() - t0
    hwm = 0
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                hwm = int(line.split()[1]) * 1024
    print(json.dumps({"seconds": dt, "triangles": len(m), "vertices": len(m.vertices),
                      "peak_rss_bytes": hwm, "volume_bytes": vol.nbytes,
                      "mesh_bytes": m.vertices.nbytes * 2 + m.faces.nbytes}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("shape", nargs="*", type=int, default=[512, 512, 256])
    ap.add_argument("--volume", default="sphere", choices=["sphere", "nmix3"])
    ap.add_argument("--dir", default="/tmp")
    ap.add_argument("--child", nargs=2)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], float(a.child[1]))
        return
    path = os.path.join(a.dir, f"misc3d_memmap_{a.volume}.npy")
    level = write(path, tuple(a.shape), a.volume)
    out = subprocess.run([sys.executable, __file__, "--child", path, str(level)],
                         check=True, capture_output=True, text=True).stdout
    res = json.loads(out)
    res.update(shape=a.shape, volume=a.volume)
    print(json.dumps(res, indent=1))
    os.remove(path)


if __name__ == "__main__":
    main()
