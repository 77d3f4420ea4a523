"""slices3d(engine="view"): the viewer's slices panel, reached over the viewer's pipe as every
scene is, headless (``MISC3D_VIEW=offscreen``) and in a real window (under xvfb-run)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import misc3d
from misc3d import view as mview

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
assert isinstance(w, misc3d.Viewer) and not w.offscreen, repr(w)
assert w in misc3d.view._OPEN  # misc3d.show() waits for it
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
print("RESULT", count, alive)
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
    _, count, alive = line[0].split()
    # the three 40x40 planes at 0.6 scale cover well over 20000 heat-coloured pixels
    assert int(count) > 20000, r.stderr[-3000:]
    assert alive == "True"
    img = np.asarray(Image.open(tmp_path / "screen.png").convert("RGB"))
    assert img.shape[:2] == (900, 1024)


def test_slices3d_goes_through_the_pipe_and_shows_the_standard_picture(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Headless: slices3d opens a viewer process, sends the SLICES request, and the panel's
    screenshot is, pixel for pixel, the standard engine's picture of the same arguments
    (every option crosses the pipe: colours, limits, overlay, alpha, layout, spacing, title,
    background, crosshairs, width and the point)."""
    assert misc3d._misc3d.HAS_VIEWER, "this build has no viewer (build with the 'view' feature)"
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")
    g = np.linspace(-2, 2, 24)
    x, y, z = np.meshgrid(g, g, g[:18], indexing="ij")
    vol = (x + 2 * y - z).astype(np.float32)
    blob = np.exp(-(x**2 + y**2 + z**2))
    args = dict(
        rlim1=(-3, 4), col1=misc3d.terrain_colors(64), rlim2=(0.3, np.inf), alpha=0.6,
        layout="clockwise", spacing=(1, 1, 1.5), main="pipe", bg="lightyellow", cross=False,
        width=360, index=(5, 17, 3),
    )  # fmt: skip
    v = misc3d.slices3d(vol, blob, **args)
    assert isinstance(v, mview.Viewer) and v.offscreen and v.is_open()
    try:
        got = np.asarray(Image.open(v.screenshot(tmp_path / "panel.png")).convert("RGBA"))
    finally:
        pid = v.pid
        v.close()
    assert not v.is_open()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    want = misc3d.slices3d(vol, blob, engine="standard", **args).to_numpy()
    assert got.shape == want.shape and got.shape[1] == 360
    np.testing.assert_array_equal(got, want)
    # a bad option is refused before any process starts
    with pytest.raises(ValueError, match="alpha"):
        misc3d.slices3d(vol, blob, alpha=2)
