"""Concurrency, kept (issue 28): calls from many Python threads at once give the serial
results, native work releases the GIL, and a raising callback in one thread disturbs no
other."""

from __future__ import annotations

import hashlib
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

import misc3d

THREADS = 8


def _ball(n: int) -> np.ndarray:
    g = np.linspace(-1, 1, n)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    return x * x + y * y + z * z + 0.3 * np.sin(5 * x) * np.cos(4 * y)


def _digest(*arrays: Any) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.shape).encode() + str(a.dtype).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _tasks(tmp: Path) -> list[Callable[[int], str]]:
    """Each task (given a distinct number) returns a digest of its result."""
    vol = _ball(48)
    pts = np.random.default_rng(1).normal(size=(3, 400))

    def contour(i: int) -> str:
        ms = misc3d.contour3d(vol, [0.4, 0.8, 1.2], engine="none")
        return _digest(*[a for m in ms for a in (m.vertices, m.faces, m.normals)])

    def render(i: int) -> str:
        m = misc3d.contour3d(vol, 0.8, engine="none", color="orange", smooth=1)
        return _digest(misc3d.draw_scene(m, engine="standard", width=120, height=100).to_numpy())

    def kde(i: int) -> str:
        return _digest(*misc3d.kde3d(pts[0], pts[1], pts[2], n=24))

    def slices(i: int) -> str:
        img = misc3d.slices3d(vol, engine="standard", index=[10, 20, 30])
        return _digest(np.asarray(img.to_numpy()))

    def export(i: int) -> str:
        m = misc3d.contour3d(vol, 0.8, engine="none", color="red")
        fmt = ["ply", "off", "stl", "glb", "obj", "asy", "idtf"][i % 7]
        p = misc3d.export_scene(m, tmp / f"t{i}.{fmt}")
        return fmt + _digest(np.frombuffer(Path(p).read_bytes(), np.uint8))

    return [contour, render, kde, slices, export]


def test_many_threads_give_the_serial_results(tmp_path: Path) -> None:
    tasks = _tasks(tmp_path)
    jobs = [(t, i) for i in range(3) for t in tasks]  # 15 mixed calls
    serial = [t(i) for t, i in jobs]
    for _ in range(2):
        with ThreadPoolExecutor(THREADS) as ex:
            parallel = list(ex.map(lambda ti: ti[0](ti[1] + 100 * 0), jobs))
        assert parallel == serial


def test_native_work_releases_the_gil() -> None:
    """A Python thread keeps counting while another contours and renders."""
    vol = _ball(120)
    stop = threading.Event()
    ticks = [0]

    def counter() -> None:
        while not stop.is_set():
            ticks[0] += 1

    th = threading.Thread(target=counter)
    th.start()
    try:
        time.sleep(0.05)
        t0 = ticks[0]
        start = time.perf_counter()
        m = misc3d.contour3d(vol, [0.5, 0.9, 1.3], engine="none")
        pic = misc3d.draw_scene(m, engine="standard", width=600, height=600)
        native = time.perf_counter() - start
        counted = ticks[0] - t0
    finally:
        stop.set()
        th.join()
    assert pic.width == 600
    # While the native calls ran (tens of ms at least), the counter ran too: it would be
    # near zero if the GIL were held.
    assert native > 0.01 and counted > 1000, (native, counted)


def test_a_raising_callback_disturbs_no_other_thread() -> None:
    vol = _ball(40)
    g = np.linspace(-1, 1, 40)
    ok_ref = misc3d.contour3d(vol, 0.8, x=g, y=g, z=g, engine="none",
                              color=lambda x, y, z: np.where(x > 0, "red", "blue"))  # fmt: skip
    ref = _digest(ok_ref.vertices, ok_ref.faces, ok_ref.color)

    def good(i: int) -> str:
        m = misc3d.contour3d(vol, 0.8, x=g, y=g, z=g, engine="none",
                             color=lambda x, y, z: np.where(x > 0, "red", "blue"))  # fmt: skip
        return _digest(m.vertices, m.faces, m.color)

    def bad(i: int) -> str:
        def boom(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
            raise RuntimeError(f"callback {i} failed")

        try:
            misc3d.contour3d(vol, 0.8, x=g, y=g, z=g, mask=boom, engine="none")
        except RuntimeError as e:
            return str(e)
        return "no error"

    with ThreadPoolExecutor(THREADS) as ex:
        futs = [ex.submit(bad if i % 2 else good, i) for i in range(24)]
        out = [f.result() for f in futs]
    for i, r in enumerate(out):
        assert r == (f"callback {i} failed" if i % 2 else ref)
