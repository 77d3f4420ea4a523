"""Issue 29: progress of long native work: the native loops report chunks done to a hook;
``progress=True`` (or an interactive session) shows a tqdm bar after 2 s, or logs without
tqdm."""

from __future__ import annotations

import logging
import sys

import numpy as np
import pytest

import misc3d
from misc3d import _misc3d, _progress


def big_volume(n: int = 160) -> np.ndarray:
    g = np.linspace(-1, 1, n, dtype=np.float32)
    s = np.sin(25 * g)
    return s[:, None, None] + s[None, :, None] + s[None, None, :]


def test_native_calls_report_their_chunks() -> None:
    seen: list[tuple[str, int, int, bool]] = []
    _misc3d.set_progress_hook(lambda *a: seen.append(a))
    try:
        # progress=False: the hook set here stays (progress=True would set its own)
        misc3d.contour3d(big_volume(), 0.3, engine="none", progress=False)  # 4M cells
        small = len(seen)
        misc3d.contour3d(big_volume(40), 0.3, engine="none", progress=False)  # no reports
        assert len(seen) == small
        misc3d.draw_scene(misc3d.datasets.teapot(), width=1100, height=1000, progress=False)
    finally:
        _misc3d.set_progress_hook(None)
    contour = [s for s in seen if s[0] == "contour3d"]
    assert contour and contour[-1][3] and contour[-1][1] == contour[-1][2] > 1
    assert all(0 <= d <= t for _, d, t, _ in seen)
    raster = [s for s in seen if s[0] == "draw_scene: raster"]
    assert raster and raster[-1] == ("draw_scene: raster", 32, 32, True)  # ceil(1000 / 32) bands


def test_progress_bar_and_logging(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture) -> None:
    pytest.importorskip("tqdm")
    monkeypatch.setattr(_progress, "DELAY", 0.0)
    misc3d.contour3d(big_volume(200), 0.3, engine="none", progress=True)
    err = capsys.readouterr().err
    assert "contour3d" in err and "chunk" in err, err
    misc3d.contour3d(big_volume(200), 0.3, engine="none", progress=False)
    assert capsys.readouterr().err == ""
    # without tqdm: records of the "misc3d" logger
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    with caplog.at_level(logging.INFO, logger="misc3d"):
        misc3d.contour3d(big_volume(200), 0.3, engine="none", progress=True)
    msgs = [r.getMessage() for r in caplog.records if r.name == "misc3d"]
    assert msgs and msgs[-1].startswith("contour3d: ") and msgs[-1].endswith("chunks (done)"), msgs
    assert capsys.readouterr().err == ""


def test_progress_default_is_interactive(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MISC3D_PROGRESS", raising=False)
    monkeypatch.delitem(sys.modules, "IPython", raising=False)
    monkeypatch.delattr(sys, "ps1", raising=False)
    assert _progress.progress_enabled(None) is False
    monkeypatch.setattr(sys, "ps1", ">>> ", raising=False)
    assert _progress.progress_enabled(None) is True
    monkeypatch.setenv("MISC3D_PROGRESS", "0")
    assert _progress.progress_enabled(None) is False
    assert _progress.progress_enabled(True) is True
    # IPython merely imported (as nbclient does) is not an interactive session
    import types

    monkeypatch.delenv("MISC3D_PROGRESS")
    monkeypatch.delattr(sys, "ps1")
    fake = types.SimpleNamespace(get_ipython=lambda: None)
    monkeypatch.setitem(sys.modules, "IPython", fake)
    assert _progress.progress_enabled(None) is False
    fake.get_ipython = lambda: object()
    assert _progress.progress_enabled(None) is True
    with pytest.raises(TypeError, match="progress: expected True, False or None"):
        misc3d.contour3d(big_volume(10), 0.3, engine="none", progress="yes")  # type: ignore[call-overload]
