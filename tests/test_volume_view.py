"""slices3d(engine="view"): the viewer's slices panel in a real window (under xvfb-run)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import misc3d

SCRIPT = r"""
import os, sys, time
import numpy as np
from PIL import Image
import misc3d
x = np.linspace(-2, 2, 40)
g = np.meshgrid(x, x, x, indexing="ij")
d = lambda t, m: np.exp(-0.5 * ((t - m) / 0.5) ** 2)
v = d(g[0], .5) * d(g[1], .5) * d(g[2], .5) + 0.7 * d(g[0], -.5) * d(g[1], -.5) * d(g[2], -.5)
w = misc3d.slices3d(v, col1=misc3d.heat_colors(256), main="slices", scale=0.6)
assert isinstance(w, misc3d._volume.SlicesWindow), repr(w)
shot = sys.argv[1]
count = 0
for i in range(90):
    time.sleep(1)
    if not w.is_open():
        break
    if os.system(f"import -window root {shot} 2>/dev/null") == 0:
        img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
        # heat colours: red (the low values) and yellow (the high ones)
        count = int(((img[..., 0] > 200) & (img[..., 2] < 80)).sum())
        if count > 20000:
            break
alive = w.is_open()
w.close()
print("RESULT", count, alive, all(not os.path.exists(f) for f in w.files))
"""


def test_slices3d_opens_the_viewer_panel_under_xvfb(tmp_path: Path) -> None:
    assert misc3d._misc3d.HAS_VIEWER, "this build has no viewer (build with the 'view' feature)"
    xvfb = shutil.which("xvfb-run")
    assert xvfb is not None, "xvfb-run is needed (apt-get install xvfb xauth imagemagick)"
    (tmp_path / "s.py").write_text(SCRIPT)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MISC3D_VIEW")}
    r = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1024x900x24", sys.executable, str(tmp_path / "s.py"),
         str(tmp_path / "screen.png")],
        capture_output=True, text=True, timeout=240, env=env,
    )  # fmt: skip
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT")]
    assert line, r.stdout[-2000:] + r.stderr[-3000:]
    _, count, alive, cleaned = line[0].split()
    # the three 40x40 planes at 0.6 scale cover well over 20000 heat-coloured pixels
    assert int(count) > 20000, r.stderr[-3000:]
    assert alive == "True" and cleaned == "True"
    img = np.asarray(Image.open(tmp_path / "screen.png").convert("RGB"))
    assert img.shape[:2] == (900, 1024)
