"""Diagnostic: what happens in the slow spells of ``render_bench.py`` (Linux, 2 CPUs or more).

Draws the 251k-triangle gyroid at 800x800 in rounds: an idle gap (or one matplotlib call with
``--mpl``), then ``--calls`` timed calls. For each call it records the wall time, the process's
CPU time, and the on-CPU and run-queue time of each of rayon's worker threads (from
``/proc/self/task/*/schedstat``). After each call it times a fixed integer loop (a C function,
compiled here with ``cc`` and loaded with ctypes; it runs without the GIL) pinned to each of the
first two CPUs alone, then on both at once. ``both/alone`` near 1 means the two virtual CPUs run
on separate cores; well above 1 means they share one (the host's SMT siblings), which the
guest's steal time does not show.

Run: ``python benches/render_spells.py [--rounds 30] [--calls 6] [--gap 1.0] [--mpl]``; writes
``benches/results/render_spells.md`` with every call and a summary by spell.
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import threading
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import misc3d

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from render_bench import (  # noqa: E402
    FULL_SPEED,
    at_full_speed,
    gyroid_mesh,
    load_probe,
    mpl_once,
    probe,
    slowdown,
)


def thread_times() -> dict[str, tuple[float, float]]:
    """On-CPU and run-queue time (ms) of each thread of this process."""
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/schedstat") as fh:
                run, wait = fh.read().split()[:2]
        except OSError:
            continue
        out[tid] = (int(run) / 1e6, int(wait) / 1e6)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--calls", type=int, default=6)
    ap.add_argument("--gap", type=float, default=1.0, help="idle seconds before each round")
    ap.add_argument("--mpl", action="store_true", help="one matplotlib call instead of the gap")
    args = ap.parse_args()
    cpus = sorted(os.sched_getaffinity(0))[:2]
    if len(cpus) < 2:
        raise SystemExit("render_spells.py needs two CPUs")
    lib = load_probe()
    mesh = gyroid_mesh(94)

    def draw() -> None:
        misc3d.draw_scene([mesh], width=800, height=800).to_numpy()

    draw()
    me = str(threading.get_native_id())
    rows = []
    for r in range(args.rounds):
        if args.mpl:
            mpl_once([mesh])
        else:
            time.sleep(args.gap)
        for i in range(args.calls):
            gc.collect()
            a = thread_times()
            t0, c0 = time.perf_counter(), time.process_time()
            draw()
            wall, cpu = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
            b = thread_times()
            # The workers: threads other than this one that ran during the call.
            workers = sorted(
                ((b[t][0] - a[t][0], b[t][1] - a[t][1]) for t in b if t in a and t != me),
                reverse=True,
            )[: len(cpus)]
            alone, both = probe(lib, cpus)
            rows.append(
                {
                    "round": r,
                    "call": i,
                    "wall": wall,
                    "cpu": cpu,
                    "workers": workers,
                    "alone": alone,
                    "both": both,
                    "ratio": slowdown(alone, both),
                }
            )
            print(
                f"{r}.{i} wall {wall:5.1f} ms cpu {cpu:5.1f} ms | workers on CPU "
                + " ".join(f"{w[0]:.1f}" for w in workers)
                + f" | probe alone {' '.join(f'{x:.2f}' for x in alone)} both "
                + f"{' '.join(f'{x:.2f}' for x in both)} ms",
                flush=True,
            )
    # The probe's full speed: its fastest time alone in this run.
    fast = min(min(x["alone"]) for x in rows)
    for x in rows:
        x["slow_alone"] = max(x["alone"]) / fast
    groups = [
        (
            "probe at full speed, alone and on both CPUs",
            [x for x in rows if at_full_speed(max(x["alone"]), x["ratio"], fast)],
        ),
        (
            "probe slower on both CPUs at once (the two CPUs share a core)",
            [x for x in rows if x["slow_alone"] < FULL_SPEED and x["ratio"] >= 1.2],
        ),
        (
            "probe slower alone too (other load on the host)",
            [x for x in rows if x["slow_alone"] >= 1.2],
        ),
    ]
    lines = [
        "# render_spells.py: the 251k gyroid's calls and the speed of the two CPUs",
        "",
        f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {args.rounds} rounds of "
        f"{args.calls} calls after {'a matplotlib call' if args.mpl else f'{args.gap} s idle'}. "
        f"After each call an integer loop ran alone on each CPU, then on both at once; its "
        f"fastest time alone in this run ({fast:.2f} ms) is its full speed. Calls between the "
        f"groups' bounds ({FULL_SPEED}-1.2) are left out.",
        "",
        "| after the call | calls | misc3d wall ms median | misc3d CPU ms median | "
        "probe alone / full speed | probe on both / alone |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, sel in groups:
        if sel:
            lines.append(
                f"| {name} | {len(sel)} | {statistics.median(x['wall'] for x in sel):.1f} | "
                f"{statistics.median(x['cpu'] for x in sel):.1f} | "
                f"{statistics.median(x['slow_alone'] for x in sel):.2f} | "
                f"{statistics.median(x['ratio'] for x in sel):.2f} |"
            )
        else:
            lines.append(f"| {name} | 0 | | | | |")
    lines += [
        "",
        "Every call: round.call, wall ms, CPU ms, the workers' on-CPU ms, probe alone / full "
        "speed, probe on both / alone.",
        "",
        "```",
    ]
    for x in rows:
        lines.append(
            f"{x['round']}.{x['call']} {x['wall']:.1f} {x['cpu']:.1f} "
            + " ".join(f"{w[0]:.1f}" for w in x["workers"])
            + f" {x['slow_alone']:.2f} {x['ratio']:.2f}"
        )
    lines += ["```", ""]
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "render_spells.md").write_text("\n".join(lines))
    print("\n".join(lines[:10]))


if __name__ == "__main__":
    main()
