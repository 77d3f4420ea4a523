"""Benchmark: misc3d's software renderer against matplotlib's plot_trisurf, in one run.

Both draw the same meshes at 800x800 to a pixel buffer:

* misc3d: ``draw_scene(scene, width=800, height=800).to_numpy()`` (default view and Phong
  lighting, 4 coverage samples per pixel), warm: one warm-up call, then the median of 21 calls
  below 300k triangles, 9 above;
* matplotlib: Agg, ``figsize=(8, 8), dpi=100``, ``plot_trisurf(..., shade=True)`` for each mesh
  (alpha for the translucent nmix3 levels), ``fig.canvas.draw()`` and ``buffer_rgba()`` into
  numpy; a new figure each time (artist creation included), one warm-up call, then the median
  of 3 calls.

The two alternate, in three rounds of 7 (or 3) misc3d calls and one matplotlib call, so that
both see the same spells of other load on a shared machine (its speed drifts by a third from
minute to minute).

Meshes: the seed's nested nmix3 contours (n = 40, five levels 0.05..0.2, alpha 0.1..0.5, heat
colours), misc3d's teapot, and gyroid isosurfaces (sin x cos y + sin y cos z + sin z cos x = 0 on
[-3π, 3π]³) of about 250k, 470k and 1M triangles from scikit-image's marching cubes (extraction
not timed).

After each timed call (not timed) a host-speed probe, an integer loop timed alone on each of two
CPUs and then on both at once, tells the calls made at the host's full speed from those made
while it ran other load on the cores under this virtual machine or ran its two CPUs on one core
(`render_spells.py`; needs Linux and a C compiler, else left out).

Run: ``python benches/render_bench.py`` (writes benches/results/render.json and render.md).
"""

from __future__ import annotations

import os

# OpenBLAS's worker threads (numpy's BLAS, used by matplotlib and scikit-image, not by misc3d)
# spin for a while after each call: on a 2-core machine they take the second core from
# misc3d's threads and count in its process time. One BLAS thread leaves matplotlib's times
# as they are (measured: 876-946 ms for the 251k gyroid either way).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import ctypes
import gc
import json
import math
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import misc3d

HERE = Path(__file__).resolve().parent
OUT = HERE / "results"


def dnorm(x: np.ndarray, mu: float, sd: float) -> np.ndarray:
    return np.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi))


def nmix3_scene(n: int = 40) -> list[misc3d.Triangles3D]:
    from skimage.measure import marching_cubes

    x = np.linspace(-2, 2, n)
    m, s = 0.5, 0.5
    v = np.zeros((n, n, n))
    for w, (mx, my, mz) in ((0.4, (m, m, m)), (0.3, (-m, -m, -m)), (0.3, (m, -1.5 * m, m))):
        v += w * dnorm(x, mx, s)[:, None, None] * dnorm(x, my, s)[None, :, None] * dnorm(x, mz, s)[None, None, :]
    th = np.linspace(0.05, 0.2, 5)
    cols = misc3d.heat_colors(5)[::-1]
    al = np.linspace(0.1, 0.5, 5)
    out = []
    step = x[1] - x[0]
    for lev, c, a in zip(th, cols, al):
        verts, faces, _, _ = marching_cubes(v, lev, spacing=(step,) * 3)
        out.append(misc3d.Triangles3D(verts - 2, faces, color=c, alpha=float(a)))
    return out


def gyroid_mesh(n: int) -> misc3d.Triangles3D:
    from skimage.measure import marching_cubes

    x = np.linspace(-3 * np.pi, 3 * np.pi, n)
    s, c = np.sin(x), np.cos(x)
    v = s[:, None, None] * c[None, :, None] + s[None, :, None] * c[None, None, :] + s[None, None, :] * c[:, None, None]
    step = x[1] - x[0]
    verts, faces, _, _ = marching_cubes(v.astype(np.float32), 0.0, spacing=(step,) * 3)
    return misc3d.Triangles3D(verts.astype(np.float32), faces, color="#d08850")


def steal_ms() -> float:
    """The machine's steal time so far (time its virtual CPUs waited for the host), in ms, from
    ``/proc/stat`` (0 where there is none)."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
        return float(fields[8]) * 1e3 / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def summary(
    ts: list[float], cs: list[float], warm: float, steal: float, sys_ms: list[float], faults: list[int]
) -> dict[str, float]:
    return {
        "median_ms": statistics.median(ts),
        "min_ms": min(ts),
        "max_ms": max(ts),
        "p25_ms": float(np.percentile(ts, 25)),
        "p75_ms": float(np.percentile(ts, 75)),
        "cpu_median_ms": statistics.median(cs),
        "warmup_ms": warm,
        "n": len(ts),
        # Steal time of both CPUs during the timed calls, per call (10 ms resolution in all).
        "steal_per_call_ms": steal / len(ts),
        # The process's system time and minor page faults per call (the kernel zeroing pages
        # that an allocator took back or never had).
        "sys_median_ms": statistics.median(sys_ms),
        "faults_median": float(statistics.median(faults)),
        "faults_max": float(max(faults)),
    }


C_SOURCE = r"""
#include <time.h>
static volatile unsigned long sink;
double spin(long n) {
    struct timespec a, b;
    unsigned long p = 1, q = 2, r = 3, s = 4, u = 5, v = 6;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < n; i++) {
        p = p * 3 + q; q ^= p >> 3; r += s * 5; s ^= r << 1; u += v ^ p; v = (v << 3) | (u >> 61);
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    sink = p + q + r + s + u + v;
    return (b.tv_sec - a.tv_sec) * 1e3 + (b.tv_nsec - a.tv_nsec) * 1e-6;
}
"""


def load_probe() -> ctypes.CDLL:
    """Compiles and loads the integer loop (needs ``cc``)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise OSError("the host-speed probe needs a C compiler (cc)")
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "spin.c").write_text(C_SOURCE)
        subprocess.run(
            [cc, "-O2", "-shared", "-fPIC", "-o", str(d / "spin.so"), str(d / "spin.c")],
            check=True,
        )
        # (loaded before the directory goes: the mapping outlives the file)
        lib = ctypes.CDLL(str(d / "spin.so"))
    lib.spin.restype = ctypes.c_double
    lib.spin.argtypes = [ctypes.c_long]
    return lib


def probe(lib: ctypes.CDLL, cpus: list[int], n: int = 1_000_000) -> tuple[list[float], list[float]]:
    """The loop's time (ms) on each CPU alone, then on all of them at once."""

    def run(c: int, out: list[float], bar: threading.Barrier | None) -> None:
        os.sched_setaffinity(0, {c})
        lib.spin(1000)
        if bar is not None:
            bar.wait()
        out[cpus.index(c)] = lib.spin(n)

    alone = [0.0] * len(cpus)
    for c in cpus:
        t = threading.Thread(target=run, args=(c, alone, None))
        t.start()
        t.join()
    both = [0.0] * len(cpus)
    bar = threading.Barrier(len(cpus))
    ts = [threading.Thread(target=run, args=(c, both, bar)) for c in cpus]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return alone, both


def slowdown(alone: list[float], both: list[float]) -> float:
    """The probe's largest slow-down on all CPUs at once against its time alone."""
    return max(b / a for a, b in zip(alone, both))


# A call is at the host's full speed when the probe after it took under this many times its
# fastest time alone, alone and on both CPUs at once.
FULL_SPEED = 1.1


def at_full_speed(alone_max: float, slow: float, fast: float) -> bool:
    """Whether a probe (its slowest time alone, its :func:`slowdown`) ran at full speed, its
    fastest time alone being `fast`."""
    return alone_max / fast < FULL_SPEED and slow < FULL_SPEED


Probe = Callable[[], tuple[float, float]]


def make_probe() -> Probe | None:
    """The host-speed probe (an integer loop timed alone on each of two CPUs, then on both at
    once, see ``render_spells.py``), or None where it cannot run (no C compiler, not Linux, one
    CPU). The probe returns (its slowest time alone in ms, its largest slow-down on both CPUs at
    once)."""
    if not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2:
        return None
    try:
        lib = load_probe()
    except (OSError, subprocess.CalledProcessError):
        return None
    cpus = sorted(os.sched_getaffinity(0))[:2]

    def run() -> tuple[float, float]:
        alone, both = probe(lib, cpus)
        return max(alone), slowdown(alone, both)

    return run


def interleaved(
    fns: list[tuple[Callable[[], object], int]], blocks: int, host: Probe | None = None
) -> list[dict[str, Any]]:
    """Times each function warm, in `blocks` rounds of `k` calls each in turn.

    Alternating the two renderers lets both see the same spells of other load on a shared
    machine, so their ratio follows the host's speed less than timing one after the other.
    With `host`, the host-speed probe runs after each timed call (not timed).
    """
    warm = []
    for fn, _ in fns:
        t0 = time.perf_counter()
        fn()
        warm.append((time.perf_counter() - t0) * 1e3)
    ts: list[list[float]] = [[] for _ in fns]
    cs: list[list[float]] = [[] for _ in fns]
    steal = [0.0 for _ in fns]
    sy: list[list[float]] = [[] for _ in fns]
    fl: list[list[int]] = [[] for _ in fns]
    pr: list[list[tuple[float, float]]] = [[] for _ in fns]
    for _ in range(blocks):
        for j, (fn, k) in enumerate(fns):
            for _ in range(k):
                gc.collect()
                s0 = steal_ms()
                r0 = resource.getrusage(resource.RUSAGE_SELF)
                t0 = time.perf_counter()
                c0 = time.process_time()
                fn()
                cs[j].append((time.process_time() - c0) * 1e3)
                ts[j].append((time.perf_counter() - t0) * 1e3)
                r1 = resource.getrusage(resource.RUSAGE_SELF)
                steal[j] += steal_ms() - s0
                sy[j].append((r1.ru_stime - r0.ru_stime) * 1e3)
                fl[j].append(r1.ru_minflt - r0.ru_minflt)
                if host is not None:
                    pr[j].append(host())
    out: list[dict[str, Any]] = []
    for t, c, w, st, y, f, p in zip(ts, cs, warm, steal, sy, fl, pr):
        d: dict[str, Any] = dict(summary(t, c, w, st, y, f))
        d["calls_ms"] = t
        d["probe"] = p
        out.append(d)
    return out


def mpl_once(meshes: list[misc3d.Triangles3D]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LightSource, to_hex

    fig = plt.figure(figsize=(8, 8), dpi=100)
    ax = fig.add_subplot(projection="3d")
    ax.set_box_aspect((1, 1, 1))
    for m in meshes:
        v = np.asarray(m.vertices, dtype=np.float64)
        ax.plot_trisurf(
            v[:, 0], v[:, 1], v[:, 2], triangles=m.faces, color=to_hex(m.color[0][:3]),
            alpha=float(m.alpha[0]), shade=True, lightsource=LightSource(azdeg=315, altdeg=45),
            linewidth=0, antialiased=False,
        )
    fig.canvas.draw()
    px = np.asarray(fig.canvas.buffer_rgba())
    assert px.shape == (800, 800, 4)
    plt.close(fig)


def main() -> None:
    load = os.getloadavg()[0]
    cases: list[tuple[str, list[misc3d.Triangles3D]]] = [
        ("nmix3 5 levels (n=40, alpha)", nmix3_scene()),
        ("teapot", [misc3d.datasets.teapot("red", "green")]),
        ("gyroid n=94", [gyroid_mesh(94)]),
        ("gyroid n=128", [gyroid_mesh(128)]),
        ("gyroid n=188", [gyroid_mesh(188)]),
    ]
    host = make_probe()
    # The probe's full speed: its fastest time alone (lowered by any faster one later).
    fast = min(host()[0] for _ in range(5)) if host is not None else math.nan
    rows = []
    for name, meshes in cases:
        ntri = sum(len(m) for m in meshes)
        ours, mpl = interleaved(
            [(lambda m=meshes: misc3d.draw_scene(m, width=800, height=800).to_numpy(), 7 if ntri < 300_000 else 3),
             (lambda m=meshes: mpl_once(m), 1)],
            blocks=3,
            host=host,
        )
        fast = min([fast] + [a for d in (ours, mpl) for a, _ in d["probe"]])
        rows.append({"scene": name, "triangles": ntri, "misc3d": ours, "mpl_trisurf": mpl,
                     "ratio": mpl["median_ms"] / ours["median_ms"],
                     "cpu_ratio": mpl["cpu_median_ms"] / ours["cpu_median_ms"]})
        print(f"{name:32s} {ntri:9d} tri  misc3d {ours['median_ms']:8.1f} ms (cpu {ours['cpu_median_ms']:.1f})  "
              f"matplotlib {mpl['median_ms']:9.1f} ms (cpu {mpl['cpu_median_ms']:.1f})  "
              f"x{rows[-1]['ratio']:.0f} wall, x{rows[-1]['cpu_ratio']:.0f} cpu, steal per call "
              f"{ours['steal_per_call_ms']:.1f} / {mpl['steal_per_call_ms']:.0f} ms, misc3d sys "
              f"{ours['sys_median_ms']:.1f} ms, faults {ours['faults_median']:.0f} "
              f"(max {ours['faults_max']:.0f})", flush=True)
        misc3d.draw_scene(meshes, width=400, height=400).save(OUT / f"render_{name.split()[0]}_{ntri}.png")
    for r in rows:
        for key in ("misc3d", "mpl_trisurf"):
            d = r[key]
            # Calls after which the probe ran at full speed, alone and on both CPUs at once.
            full = [t for t, p in zip(d["calls_ms"], d["probe"]) if at_full_speed(*p, fast)]
            d["full_speed_calls"] = len(full)
            d["full_speed_median_ms"] = statistics.median(full) if full else math.nan
    info = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "python": sys.version.split()[0],
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "numpy": np.__version__,
        "load": f"{load:.1f}",
    }
    import matplotlib

    info["matplotlib"] = matplotlib.__version__
    (OUT / "render.json").write_text(json.dumps({"info": info, "rows": rows}, indent=1))
    lines = [
        "# draw_scene vs matplotlib plot_trisurf (800x800, warm, one run)",
        "",
        f"Run {info['date']}, {info['cpus']} CPUs, python {info['python']}, numpy {info['numpy']}, "
        f"matplotlib {info['matplotlib']}. `python benches/render_bench.py` regenerates this file.",
        "",
        f"Load average at the start: {info['load']}. Wall time is what a user waits; CPU time "
        "(process time, all threads) is the work done, less sensitive to other processes on a "
        "shared machine. Steal time (from `/proc/stat`, both CPUs, 10 ms resolution) is time the "
        "virtual machine's CPUs waited for its host during the timed calls.",
        "",
        "| scene | triangles | misc3d wall ms: median (quartiles; min–max) | misc3d CPU ms | matplotlib wall ms | matplotlib CPU ms | speed-up wall | speed-up CPU | steal ms per call: misc3d, matplotlib | misc3d per call: system ms, page faults (max) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['triangles']:,} | {r['misc3d']['median_ms']:.1f} "
            f"({r['misc3d']['p25_ms']:.1f}–{r['misc3d']['p75_ms']:.1f}; "
            f"{r['misc3d']['min_ms']:.1f}–{r['misc3d']['max_ms']:.1f}) | {r['misc3d']['cpu_median_ms']:.1f} | "
            f"{r['mpl_trisurf']['median_ms']:.0f} | {r['mpl_trisurf']['cpu_median_ms']:.0f} | "
            f"{r['ratio']:.0f}× | {r['cpu_ratio']:.0f}× | "
            f"{r['misc3d']['steal_per_call_ms']:.1f}, {r['mpl_trisurf']['steal_per_call_ms']:.0f} | "
            f"{r['misc3d']['sys_median_ms']:.1f}, {r['misc3d']['faults_median']:.0f} "
            f"({r['misc3d']['faults_max']:.0f}) |"
        )
    if host is not None:
        lines += [
            "",
            "Host speed during the calls: after each timed call an integer loop ran alone on each "
            "CPU, then on both at once (`render_spells.py`). A call counts as at full host speed "
            f"when the loop took under {FULL_SPEED}× its fastest time alone ({fast:.2f} ms) and "
            f"under {FULL_SPEED}× "
            "that on both CPUs at once. Slower, the host was running other load on the cores "
            "under these virtual CPUs, or ran the two on one core, neither of which steal time "
            "shows.",
            "",
            "| scene | misc3d calls at full host speed | their median ms | matplotlib calls at "
            "full host speed | their median ms | speed-up of these medians |",
            "|---|---:|---:|---:|---:|---:|",
        ]

        def med(d: dict[str, Any], spec: str) -> str:
            return format(d["full_speed_median_ms"], spec) if d["full_speed_calls"] else "–"

        for r in rows:
            o, m = r["misc3d"], r["mpl_trisurf"]
            both = o["full_speed_calls"] and m["full_speed_calls"]
            lines.append(
                f"| {r['scene']} | {o['full_speed_calls']} of {o['n']} | {med(o, '.1f')} | "
                f"{m['full_speed_calls']} of {m['n']} | {med(m, '.0f')} | "
                + (f"{m['full_speed_median_ms'] / o['full_speed_median_ms']:.0f}×" if both else "–")
                + " |"
            )
    lines += [
        "",
        "VTK off-screen on llvmpipe (same machine, earlier run, `/work/shared/bench/results/peers-render.md`): "
        "gyroid128 (469,184 triangles) 455 ms cold, 332 ms warm, 284 ms warm without PNG.",
        "",
    ]
    (OUT / "render.md").write_text("\n".join(lines))


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    main()
