"""The notebook widget: a notebook run for real with nbclient (the widget's model and its binary
buffers in the saved widget state), and in JupyterLab in headless Chromium (the canvas shows
the mesh; widget.screenshot() round-trips through the browser)."""

from __future__ import annotations

import base64
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

import misc3d
from misc3d import _webscene
from webpage import decode_png, mask, start_chromium, wait_for

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"

CELLS = [
    "import misc3d\nw = misc3d.widget(misc3d.teapot(color='red'), height=300)\nw",
    "w.add(misc3d.teapot(color='blue').translate(3, 0, 0))\nlen(w.scene['meshes'])",
    "misc3d.teapot()",
    "import numpy as np\nx = np.linspace(-1, 1, 20)\n"
    "c = misc3d.contour3d(lambda x, y, z: x**2 + y**2 + z**2, 0.5, x, x, x, engine='notebook')\n"
    "type(c).__name__",
    "misc3d.draw_scene(misc3d.teapot(), engine='view')",
]


def make_notebook(path: Path, cells: list[str]) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, str(path))


def test_nbclient_run_keeps_the_model_with_binary_buffers(tmp_path) -> None:
    path = tmp_path / "w.ipynb"
    make_notebook(path, CELLS)
    nb = nbformat.read(str(path), as_version=4)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    old = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3", store_widget_state=True).execute()
    finally:
        os.environ.clear()
        os.environ.update(old)
    out0 = nb.cells[0].outputs[0]
    assert WIDGET_VIEW in out0["data"] and "image/png" in out0["data"]
    model_id = out0["data"][WIDGET_VIEW]["model_id"]
    state = nb.metadata["widgets"][WIDGET_STATE]["state"][model_id]
    assert state["model_name"] == "AnyModel"
    # the meshes are binary buffers (base64 in the saved state), not JSON lists
    paths = {tuple(b["path"]): b for b in state["buffers"]}
    pos = paths[("scene", "meshes", 0, "positions")]
    assert pos["encoding"] == "base64"
    raw = np.frombuffer(base64.b64decode(pos["data"]), dtype=np.float32).reshape(-1, 3)
    spec, view = _webscene.scene_spec(misc3d.teapot())
    np.testing.assert_array_equal(raw, spec["meshes"][0]["positions"])
    idx = np.frombuffer(base64.b64decode(paths[("scene", "meshes", 0, "indices")]["data"]),
                        dtype=np.uint32)  # fmt: skip
    assert len(idx) == 3 * 3751
    mesh_state = state["state"]["scene"]["meshes"][0]
    assert "positions" not in mesh_state and "indices" not in mesh_state  # moved to buffers
    assert mesh_state["n_triangles"] == 3751
    assert state["state"]["fallback_png"].startswith("iVBOR")  # draw_scene's picture
    # Without a kernel: the notebook as HTML keeps the widget state (the scene and its
    # buffers, for the widget to draw again) and draw_scene's picture.
    from nbconvert import HTMLExporter

    body, _ = HTMLExporter().from_notebook_node(nb)
    assert WIDGET_STATE in body and out0["data"]["image/png"][:40] in body
    # add() drew the second teapot into the same widget
    assert nb.cells[1].outputs[0]["data"]["text/plain"] == "2"
    assert ("scene", "meshes", 1, "positions") in paths
    # a Triangles3D as the last expression stays a PNG
    assert set(nb.cells[2].outputs[0]["data"]) == {"image/png", "text/plain"}
    # contour3d(engine="notebook") and engine="view" without a display give widgets
    assert "SceneWidget" in nb.cells[3].outputs[0]["data"]["text/plain"]
    assert WIDGET_VIEW in nb.cells[4].outputs[0]["data"]


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return int(port)


@pytest.fixture(scope="module")
def jupyterlab(tmp_path_factory):
    root = tmp_path_factory.mktemp("lab")
    make_notebook(
        root / "w.ipynb",
        [
            "import misc3d\nw = misc3d.widget(misc3d.teapot(color='red'), height=300)\nw",
            "img = w.screenshot()\nimport numpy as np\na = img.to_numpy()\n"
            "print('SHOT', img.width, img.height, int((np.abs(a[..., :3].astype(int) - 255)"
            ".max(axis=-1) > 8).sum()))",
            "w.add(misc3d.teapot(color='blue').translate(0, 0, 3));",
            "x = np.linspace(-2, 2, 256, dtype=np.float32)\n"
            "X, Y, Z = np.meshgrid(x, x, x, indexing='ij', sparse=True)\n"
            "v = np.exp(-(X**2 + 2 * Y**2 + 3 * Z**2)).astype(np.float32)\n"
            "p = misc3d.slices3d(v, v * (np.abs(X) < 0.5), engine='notebook', rlim2=(0.2, 1))\n"
            "p",
            "r = np.array(p.redraw_ms[1:])\n"
            "print('MOVES', len(r), round(float(np.median(r)), 1), p.sliders['i'].value)",
        ],
    )
    port = free_port()
    token = "misc3dtest"
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["JUPYTER_CONFIG_DIR"] = str(root / ".jupyter")
    log = open(root / "lab.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
         "--ip=127.0.0.1", f"--IdentityProvider.token={token}", "--ServerApp.root_dir=" + str(root),
         "--LabApp.expose_app_in_browser=True", "--ServerApp.disable_check_xsrf=True",
         "--allow-root"],
        stdout=log, stderr=subprocess.STDOUT, env=env,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    t0 = time.time()
    while True:
        try:
            urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2)
            break
        except OSError:
            if time.time() - t0 > 90 or proc.poll() is not None:
                proc.kill()
                raise RuntimeError((root / "lab.log").read_text()) from None
            time.sleep(0.5)
    yield url, token, root
    proc.terminate()
    try:
        proc.wait(20)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


def run_cell(d, i: int) -> None:
    """Runs cell ``i`` of the open notebook."""
    d.execute_script(
        "const nb = jupyterapp.shell.currentWidget.content; nb.activeCellIndex = arguments[0];"
        "jupyterapp.commands.execute('notebook:run-cell');", i,
    )  # fmt: skip


def test_jupyterlab_shows_the_mesh_and_screenshots(jupyterlab) -> None:
    url, token, root = jupyterlab
    d = start_chromium(["--window-size=1200,1000"])
    try:
        d.get(f"{url}/lab/tree/w.ipynb?token={token}")
        wait_for(d, "window.jupyterapp && document.querySelector('.jp-Notebook')", 120)
        cells = iter(range(10))
        # wait for the kernel, then run every cell
        wait_for(
            d, "(() => { const w = jupyterapp.shell.currentWidget; return w && w.sessionContext"
            " && w.sessionContext.session && w.sessionContext.session.kernel && "
            "w.sessionContext.session.kernel.connectionStatus === 'connected'; })()", 120,
        )  # fmt: skip
        # the first cell shows the widget; the second (once the view has drawn) screenshots
        run_cell(d, next(cells))
        wait_for(d, "globalThis.misc3dViewers && misc3dViewers.length && misc3dViewers[0].frames > 0",
                 120)  # fmt: skip
        got = decode_png(d.execute_script("return misc3dViewers[0].screenshot();"))
        m = mask(got)
        assert got.shape[0] == 300 and m.mean() > 0.03
        # the teapot is red: its lit pixels are red-dominant
        px = got[m][:, :3].astype(float)
        assert (px[:, 0] > px[:, 1] + 30).mean() > 0.8
        assert d.execute_script("return misc3dViewers[0].messages;") == []
        # widget.screenshot() returns the canvas (sent by the view through the widget's
        # state) to the kernel
        time.sleep(1.0)
        run_cell(d, next(cells))
        text = wait_for(
            d, "[...document.querySelectorAll('.jp-OutputArea-output')].map(e => e.textContent)"
            ".find(t => t.includes('SHOT'))", 120,
        )  # fmt: skip
        assert text.strip().startswith("SHOT"), text
        _, w, h, n = text.strip().split()[:4]
        assert int(h) == 300 and int(w) > 300 and int(n) > 0.03 * int(w) * int(h)
        # widget.add() draws the new mesh into the shown view; the camera stays turned
        d.execute_script("misc3dViewers[0].turn(50, 0); misc3dViewers[0].drawNow();")
        turned = d.execute_script("return misc3dViewers[0].state().R;")
        run_cell(d, next(cells))
        wait_for(d, "misc3dViewers.length === 1 && misc3dViewers[0].items.length === 2", 60)
        assert d.execute_script("return misc3dViewers[0].state().R;") == turned
        both = decode_png(d.execute_script("return misc3dViewers[0].screenshot();"))
        px = both[mask(both)][:, :3].astype(int)
        assert (px[:, 2] > px[:, 0] + 30).sum() > 500  # the blue teapot shows
        # slices3d(engine="notebook") at 256^3: the sliders redraw the planes
        run_cell(d, next(cells))
        wait_for(d, "globalThis.misc3dSlices && misc3dSlices.length && misc3dSlices[0].draws > 0",
                 120)  # fmt: skip
        first = decode_png(d.execute_script("return misc3dSlices[0].canvas.toDataURL();"))
        from selenium.webdriver.common.keys import Keys

        handle = d.find_element("css selector", ".widget-slider .noUi-handle")
        d.execute_script("arguments[0].scrollIntoView(); arguments[0].focus();", handle)
        for _ in range(10):
            handle.send_keys(Keys.ARROW_RIGHT)
            time.sleep(0.1)
        wait_for(d, "misc3dSlices[0].draws >= 6", 60)
        moved = decode_png(d.execute_script("return misc3dSlices[0].canvas.toDataURL();"))
        assert first.shape == moved.shape and first.shape[1] == 640
        assert np.abs(moved.astype(int) - first.astype(int)).max() > 50  # the planes moved
        run_cell(d, next(cells))
        text = wait_for(
            d, "[...document.querySelectorAll('.jp-OutputArea-output')].map(e => e.textContent)"
            ".find(t => t.startsWith('MOVES'))", 60,
        )  # fmt: skip
        _, n_moves, median_ms, i_now = text.split()
        assert int(n_moves) >= 5 and int(i_now) >= 128 + 5
        # each move's redraw (render + hand-over to the widget) within 50 ms, with slack for
        # a loaded CI machine (measured: see benches/README-notebook.md)
        assert float(median_ms) < 100, text
    finally:
        d.quit()
