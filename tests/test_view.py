"""The viewer from Python (engine="view"): offscreen viewer processes on lavapipe, the pipe
protocol's failure modes, the no-display fallback, the console script, and one real window
under xvfb-run."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import misc3d
from conftest import soup_mesh
from misc3d import view as mview


def _teapot(**kw: object) -> misc3d.Triangles3D:
    t = misc3d.datasets.teapot()
    return misc3d.Triangles3D(t.vertices, t.faces, **kw)  # type: ignore[arg-type]


@pytest.fixture
def offscreen(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")


def _no_zombie(pid: int) -> None:
    # reaped: waitpid on it fails, and /proc has no entry (a zombie would still be listed)
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    assert not Path(f"/proc/{pid}").exists()


def _rgb(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


def test_viewer_lifecycle_add_screenshot_close(offscreen: None, tmp_path: Path) -> None:
    ball = soup_mesh("a_ball_len20.csv", color="red")
    v = misc3d.draw_scene(ball, engine="view")
    assert isinstance(v, mview.Viewer) and v.is_open()
    info = v.info()
    if os.environ.get("MISC3D_ALLOW_ANY_ADAPTER") != "1":
        assert "Vulkan" in info and "Cpu" in info, info  # lavapipe, not a GL fallback
    a = v.screenshot(tmp_path / "one.png", 160, 120)
    img1 = _rgb(a)
    assert img1.shape == (120, 160, 3)
    red = (img1[..., 0] > 120) & (img1[..., 1] < 90) & (img1[..., 2] < 90)
    assert red.mean() > 0.1, "the ball is missing"
    # a second mesh, next to the ball, in blue: the picture gains blue pixels
    tp = _teapot(color="blue")
    tp = misc3d.Triangles3D(
        np.asarray(tp.vertices) * 0.3 + [3.5, 0, 0], np.asarray(tp.faces), color="blue"
    )
    assert v.add(tp) is v
    img2 = _rgb(v.screenshot(tmp_path / "two.png", 160, 120))
    blue = (img2[..., 2] > 120) & (img2[..., 0] < 90) & (img2[..., 1] < 90)
    assert blue.sum() > 50, "the added mesh is missing"
    pid = v.pid
    v.close()
    assert not v.is_open()
    _no_zombie(pid)
    with pytest.raises(mview.ViewerError):
        v.add(ball)


def test_add_true_joins_the_last_window(offscreen: None, tmp_path: Path) -> None:
    ball = soup_mesh("a_ball_len20.csv", color="red")
    v = mview.draw_scene_view(ball)
    try:
        w = mview.draw_scene_view(_teapot(color="green"), add=True)
        assert w is v
    finally:
        v.close()


def test_points_are_drawn(offscreen: None, tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    pts = misc3d.Points3D(rng.uniform(-1, 1, (200, 3)), [[0, 0, 1, 1]], 0.8, radius=0.08)
    v = mview.draw_scene_view(pts)
    try:
        img = _rgb(v.screenshot(tmp_path / "p.png", 100, 100))
    finally:
        v.close()
    blueish = (img[..., 2] > 150) & (img[..., 0] < 150)
    assert blueish.mean() > 0.05


def test_crashed_viewer_is_an_exception_not_a_hang(offscreen: None) -> None:
    v = mview.draw_scene_view(soup_mesh("a_ball_len20.csv"))
    os.kill(v.pid, signal.SIGKILL)
    time.sleep(0.2)
    t0 = time.monotonic()
    with pytest.raises(mview.ViewerError, match="not running|closed"):
        v.add(_teapot())
    assert time.monotonic() - t0 < 5
    pid = v.pid
    v.close()
    _no_zombie(pid)


def test_hung_viewer_times_out(
    offscreen: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    v = mview.draw_scene_view(soup_mesh("a_ball_len20.csv"))
    monkeypatch.setenv("MISC3D_VIEW_TIMEOUT", "1.5")
    os.kill(v.pid, signal.SIGSTOP)
    try:
        t0 = time.monotonic()
        with pytest.raises(mview.ViewerError, match="did not answer"):
            v.screenshot(tmp_path / "x.png")
        assert time.monotonic() - t0 < 10
    finally:
        os.kill(v.pid, signal.SIGCONT)
        v.close()


def test_no_display_falls_back_to_standard(monkeypatch: pytest.MonkeyPatch) -> None:
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "MISC3D_VIEW"):
        monkeypatch.delenv(k, raising=False)
    calls: list[dict[str, object]] = []
    from misc3d import _engines

    real = _engines._PROVIDED[("scene", "standard")]

    def spy_draw_scene(scene: object, **kw: object) -> object:
        calls.append(kw)
        return real(scene, **kw)

    # the standard engine, as the dispatch module reaches it
    monkeypatch.setitem(_engines._PROVIDED, ("scene", "standard"), spy_draw_scene)
    monkeypatch.setattr(_engines, "_WARNED", False)
    with pytest.warns(RuntimeWarning, match="no display"):
        out = mview.draw_scene_view(_teapot(), light=(1, 0, 1), width=64, height=48)
    # a Viewer drawn by the software renderer (issue 29: the README's viewer.add(...) works)
    assert isinstance(out, mview.SoftwareViewer) and isinstance(out, mview.Viewer)
    assert calls[0]["light"] == (1, 0, 1)
    assert out.image.width == 64 and out.image.height == 48
    # warns once only
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert isinstance(mview.draw_scene_view(_teapot()), mview.SoftwareViewer)
    out.close()


def test_bad_arguments() -> None:
    with pytest.raises(TypeError, match="unexpected"):
        mview.draw_scene_view(_teapot(), colour="red")


def _npy(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def test_console_script_bad_npy_exit_2(tmp_path: Path) -> None:
    good = tmp_path / "good.npy"
    np.save(good, np.zeros((4, 4, 4), dtype=np.float32))
    raw = good.read_bytes()
    cases = {
        "truncated.npy": (raw[:-10], "truncated data"),
        "complex.npy": (None, "unsupported dtype"),
        "junk.npy": (b"junk" * 10, "bad magic"),
    }
    np.save(tmp_path / "complex.npy", np.zeros((2, 2, 2), dtype=np.complex64))
    for name, (data, want) in cases.items():
        p = tmp_path / name
        if data is not None:
            p.write_bytes(data)
        r = subprocess.run(
            [sys.executable, "-m", "misc3d.view", str(p), "--screenshot", str(tmp_path / "n.png")],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 2, r.stderr
        assert want in r.stderr and "Traceback" not in r.stderr and "panicked" not in r.stderr


def test_console_script_screenshot_of_volume_any_order_and_dtype(tmp_path: Path) -> None:
    g = np.linspace(-2, 2, 24)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    ball = x**2 + y**2 + z**2
    outs = []
    for name, arr in [
        ("c.npy", ball.astype(np.float64)),
        ("f.npy", np.asfortranarray(ball.astype(np.float32))),
        ("i.npy", (ball * 10).astype(np.int16)),
    ]:
        np.save(tmp_path / name, arr)
        level = "30" if name == "i.npy" else "3"
        png = tmp_path / f"{name}.png"
        r = subprocess.run(
            [sys.executable, "-m", "misc3d.view", str(tmp_path / name), "--level", level,
             "--size", "96x96", "--screenshot", str(png)],
            capture_output=True, text=True, timeout=120,
            env={**os.environ, "MISC3D_VIEW": "offscreen"},
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        outs.append(_rgb(png))
    # C and Fortran order give the same picture
    assert np.abs(outs[0] - outs[1]).max() <= 2
    assert ((outs[2][..., 0] > 120) & (outs[2][..., 1] < 90)).mean() > 0.1


def test_real_window_under_xvfb(tmp_path: Path) -> None:
    xvfb = shutil.which("xvfb-run")
    assert xvfb is not None, "xvfb-run is needed (apt-get install xvfb xauth x11-apps imagemagick)"
    g = np.linspace(-2, 2, 30)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    np.save(tmp_path / "ball.npy", (x**2 + y**2 + z**2).astype(np.float32))
    shot = tmp_path / "screen.png"
    script = (
        f"{sys.executable} -m misc3d.view {tmp_path / 'ball.npy'} --level 3 --size 500x500 & "
        "pid=$!; for i in $(seq 1 60); do sleep 1; "
        f"import -window root {shot} 2>/dev/null && "
        f"[ $(convert {shot} -fuzz 20% -fill black +opaque red -fill white -opaque red "
        "-format '%[fx:mean]' info:) != 0 ] && break; done; kill $pid; wait $pid; true"
    )
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MISC3D_VIEW")
    }
    r = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1024x768x24", "sh", "-c", script],
        capture_output=True, text=True, timeout=180, env=env,
    )  # fmt: skip
    assert shot.exists(), r.stderr
    img = _rgb(shot)
    red = (img[..., 0] > 100) & (img[..., 1] < 80) & (img[..., 2] < 80)
    # the surface covers a good part of the 500x500 scene area of a 1024x768 screen
    assert red.sum() > 20000, f"{red.sum()} red pixels; {r.stderr[-2000:]}"


def test_slices3d_panel_in_the_viewer(offscreen: None, tmp_path: Path) -> None:
    from misc3d._colors import palette_colors

    g = np.linspace(-2, 2, 20)
    x, y, z = np.meshgrid(g, g, g[:15], indexing="ij")
    vol = np.exp(-(x**2 + 2 * y**2 + z**2))
    opts = {
        "col1": palette_colors(misc3d.gray_colors(512), "col1"),
        "rlim1": (float(vol.min()), float(vol.max())),
        "width": 320,
        "main": "",
    }
    shots = []
    for index in ([10, 10, 7, 0], [2, 3, 1, 0]):
        # the panel over the pipe protocol (SLICES); headless screenshots are its picture
        v = mview.slices3d_view(vol, None, index=index, **opts)
        assert isinstance(v, mview.Viewer)
        try:
            shots.append(_rgb(v.screenshot(tmp_path / "s.png")))
        finally:
            pid = v.pid
            v.close()
        _no_zombie(pid)
    a, b = shots
    assert a.shape[1] == 320 and a.shape == b.shape
    # grey levels of the volume through the centre: bright (the blob's peak) and dark pixels
    grey = (np.abs(a[..., 0] - a[..., 1]) < 3) & (np.abs(a[..., 1] - a[..., 2]) < 3)
    assert grey.mean() > 0.3 and a[grey].max() - a[grey].min() > 100
    # a point away from the peak gives other planes
    assert np.abs(a - b).max() > 50


@pytest.mark.parametrize("suffix", [".ply", ".off", ".obj", ".glb"])
def test_console_script_opens_exported_meshes(suffix: str, tmp_path: Path) -> None:
    """What ``export_scene`` writes, ``misc3d-view`` shows (headless screenshot)."""
    tp = _teapot(color="red")
    path = tmp_path / f"teapot{suffix}"
    misc3d.export_scene(tp, path)
    png = tmp_path / "shot.png"
    r = subprocess.run(
        [sys.executable, "-m", "misc3d.view", str(path), "--size", "120x120", "--screenshot", str(png)],
        capture_output=True, text=True, timeout=120,
        env={**os.environ, "MISC3D_VIEW": "offscreen"},
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    img = _rgb(png)
    fg = np.abs(img - 255).max(axis=2) > 10
    assert fg.mean() > 0.1, f"{suffix}: nothing drawn"
    if suffix != ".off":  # OFF carries no colours: drawn grey
        red = (img[..., 0] > 100) & (img[..., 1] < 60) & (img[..., 2] < 60)
        assert red.sum() > 0.3 * fg.sum(), f"{suffix}: colours lost"
