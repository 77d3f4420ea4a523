"""Issue 29: Ctrl-C during native work. A child Python runs a long render and a long contour;
SIGINT stops each within a second with KeyboardInterrupt, and the interpreter stays usable."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

CHILD = r"""
import sys, time
import numpy as np
import misc3d

what = sys.argv[1]
if what == "render":
    g = np.linspace(-1, 1, 120)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    v = np.sin(9 * x) + np.sin(9 * y) + np.sin(9 * z)
    mesh = misc3d.contour3d(v, 0.2, engine="none", smooth=3)
    job = lambda: misc3d.draw_scene(mesh, width=4000, height=4000)
elif what == "contour":
    # 134M uint8 cells (134 MB), twelve levels: each level is a native call of about 1 s
    n = 512
    s = (40 * np.sin(6 * np.linspace(-1, 1, n)) + 42).astype(np.uint8)
    v = s[:, None, None] + s[None, :, None] + s[None, None, :]
    job = lambda: misc3d.contour3d(v, np.linspace(60.5, 180.5, 12), engine="none")
print("ready", flush=True)
t0 = time.perf_counter()
try:
    job()
    print("finished", time.perf_counter() - t0, flush=True)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t0, flush=True)
# the interpreter goes on: native work runs again, with nothing left over from the stop
g = np.linspace(-2, 2, 20)
ball = misc3d.contour3d(lambda x, y, z: x**2 + y**2 + z**2, 4, g, g, g, engine="none")
img = misc3d.draw_scene(ball, width=50, height=50)
print("usable", len(ball), img.width, flush=True)
"""


@pytest.mark.parametrize("what", ["render", "contour"])
def test_ctrl_c_stops_native_work(what: str) -> None:
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, what],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        assert line.strip() == "ready", line + p.stderr.read() if p.stderr else ""
        time.sleep(0.6)  # well inside the native call (it runs for several seconds)
        t_sig = time.perf_counter()
        os.kill(p.pid, signal.SIGINT)
        line = p.stdout.readline()
        t_back = time.perf_counter() - t_sig
        assert line.startswith("interrupted"), line
        assert t_back < 1.0, f"{what}: KeyboardInterrupt {t_back:.2f} s after SIGINT"
        rest, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
        assert rest.split() == ["usable", "3308", "50"], rest + err
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
