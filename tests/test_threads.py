"""Where misc3d's worker threads run: spread over the CPUs at the start of each call (Linux,
unless ``MISC3D_SPREAD_THREADS=0``), or pinned (``MISC3D_PIN_THREADS=1``, opt-in)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

# Run in a fresh interpreter (the pool is configured when the extension loads): draw pictures
# so that the workers exist (the second after an idle spell, so that the workers are steered
# again when spreading), then report each thread's CPU set.
PROBE = r"""
import json, os, time
import misc3d
from misc3d import _misc3d, datasets
misc3d.draw_scene(datasets.teapot(), width=64, height=64).to_numpy()
time.sleep(0.01)
misc3d.draw_scene(datasets.teapot(), width=64, height=64).to_numpy()
masks = {}
for tid in os.listdir("/proc/self/task"):
    try:
        masks[tid] = sorted(os.sched_getaffinity(int(tid)))
    except OSError:
        pass
print(json.dumps({"pinned": _misc3d.PINNED_THREADS, "spread": _misc3d.SPREAD_THREADS,
                  "masks": list(masks.values()),
                  "allowed": sorted(os.sched_getaffinity(0))}))
"""


def probe(**env: str) -> dict:
    e = {
        k: v
        for k, v in os.environ.items()
        if k not in ("MISC3D_PIN_THREADS", "MISC3D_SPREAD_THREADS", "RAYON_NUM_THREADS")
    }
    e.update(env)
    out = subprocess.run(
        [sys.executable, "-c", PROBE], env=e, capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_threads_are_spread_not_pinned_by_default() -> None:
    # Each call steers the workers onto CPUs of their own and lets them go again: afterwards
    # every thread may run on every allowed CPU.
    r = probe()
    assert r["pinned"] == 0
    assert r["spread"] is sys.platform.startswith("linux")
    assert all(m == r["allowed"] for m in r["masks"])


def test_spreading_can_be_switched_off() -> None:
    r = probe(MISC3D_SPREAD_THREADS="0")
    assert r["pinned"] == 0
    assert r["spread"] is False
    assert all(m == r["allowed"] for m in r["masks"])


def test_pinning_gives_each_worker_one_cpu() -> None:
    r = probe(MISC3D_PIN_THREADS="1")
    allowed = r["allowed"]
    single = [m for m in r["masks"] if len(m) == 1]
    if len(allowed) < 2:
        # One CPU: nothing to spread, nothing pinned.
        assert r["pinned"] == 0
        assert all(m == allowed for m in r["masks"])
        return
    assert r["pinned"] == len(allowed)
    assert r["spread"] is False  # pinned workers are not steered
    # One worker per allowed CPU, each on its own; the interpreter's thread keeps them all.
    assert sorted(m[0] for m in single) == allowed
    assert r["masks"].count(allowed) >= 1


def test_no_pinning_when_the_pool_size_differs_from_the_cpus() -> None:
    r = probe(MISC3D_PIN_THREADS="1", RAYON_NUM_THREADS="1")
    assert r["pinned"] == 0
    assert all(m == r["allowed"] for m in r["masks"])
