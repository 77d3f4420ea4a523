"""Markdown table of a ``peers_mc.py time`` JSON with misc3d's ratios against each peer.

    python benches/mc_table.py benches/results/peers-mc-256.json > benches/results/peers-mc-256.md
"""

from __future__ import annotations

import json
import sys


def main(path: str) -> None:
    d = json.load(open(path))
    res = d["results"]
    vols = list(dict.fromkeys(r["volume"] for r in res))
    peers = list(dict.fromkeys(r["peer"] for r in res))
    t = {(r["volume"], r["peer"]): r for r in res}
    m = d["machine"]
    print(f"# misc3d vs marching-cubes peers, n = {res[0]['n']} (median of {d['repeats']}, ms)\n")
    print(f"Run {d['started']} UTC, {m['nproc']} cores ({m['cpu']}, {m['lscpu Hypervisor vendor']}), "
          f"{m['mem_total_gib']} GiB; load average at start {m['loadavg_at_start'][0]:.1f}. "
          + ", ".join(f"{k} {v}" for k, v in d["versions"].items() if v) + ".\n")
    print("| volume | " + " | ".join(peers) + " | peer / misc3d | triangles (misc3d) |")
    print("|---|" + "---:|" * len(peers) + "---|---:|")
    for v in vols:
        me = t[(v, "misc3d")]["median_ms"]
        ratios = ", ".join(
            f"{p} {t[(v, p)]['median_ms'] / me:.2f}x" for p in peers if p not in ("misc3d",) and (v, p) in t
        )
        cells = " | ".join(f"{t[(v, p)]['median_ms']:.1f}" if (v, p) in t else "" for p in peers)
        print(f"| {v} | {cells} | {ratios} | {t[(v, 'misc3d')]['ntri']} |")
    print("\nRatios above 1 mean misc3d is faster (floor_reduce: the time numpy needs to read the "
          "volume once, so a ratio below 1 is expected there: misc3d's time is that many floors).")


if __name__ == "__main__":
    main(sys.argv[1])
