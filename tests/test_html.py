"""export_scene(scene, "x.html"): the one-file page, opened in headless Chromium (WebGL2 on
SwiftShader), against draw_scene's picture of the same view.

Tolerances (400 x 400 pictures on white): the silhouettes (pixels off the background by more
than 8/255) overlap with IoU >= 0.99 for meshes and >= 0.92 for the quakes' 1000 small discs,
and the colours inside both silhouettes differ by at most 3/255 (meshes) and 8/255 (discs) on
average per channel. Measured (Chromium 156, SwiftShader): IoU 0.997-0.999 and 0.7-1.5/255
for the four meshes, 0.945 and 5.1/255 for the discs (whose anti-aliased rims differ most).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import misc3d
from fields import nmix3
from misc3d import _misc3d as native
from misc3d import _webscene
from webpage import compare, messages, open_page, shot, start_chromium

SIZE = 400


@pytest.fixture(scope="module")
def browser():
    d = start_chromium()
    yield d
    d.quit()


def nmix3_scene() -> list[misc3d.Triangles3D]:
    x = np.linspace(-2, 2, 40)
    th = np.linspace(0.05, 0.2, 5)
    al = np.linspace(0.1, 0.5, 5)
    return misc3d.contour3d(nmix3, th, x, x, x, color=misc3d.heat_colors(5)[::-1],
                            alpha=list(al), engine="none")  # fmt: skip


def quakes_scene() -> misc3d.Points3D:
    q = misc3d.datasets.quakes()
    pos = np.c_[q["long"], q["lat"], -q["depth"] / 50]
    mag = q["mag"]
    cols = misc3d._colors.to_rgba(misc3d.heat_colors(10))
    c = cols[np.clip(((mag - mag.min()) / np.ptp(mag) * 9.999).astype(int), 0, 9)]
    return misc3d.Points3D(pos, c, radius=0.25)


def reference(scene, **kw) -> np.ndarray:
    img = misc3d.draw_scene(scene, width=SIZE, height=SIZE, col_bg="white", **kw)
    return img.to_numpy()


def page(tmp_path, scene, name, **kw) -> str:
    return misc3d.export_scene(scene, str(tmp_path / f"{name}.html"), **kw)


@pytest.mark.parametrize(
    "name, make, iou_min, diff_max",
    [
        ("teapot", lambda: misc3d.teapot(color="red", color2="green"), 0.99, 3.0),
        ("teapot_metal_smooth2",
         lambda: misc3d.teapot(color="steelblue").update(material="metal", smooth=2), 0.99, 3.0),
        ("teapot_shiny_smooth1",
         lambda: misc3d.teapot(color="gold").update(material="shiny", smooth=1), 0.99, 3.0),
        ("nmix3", nmix3_scene, 0.99, 3.0),
        ("quakes", quakes_scene, 0.92, 8.0),
    ],
)  # fmt: skip
def test_page_matches_draw_scene(browser, tmp_path, name, make, iou_min, diff_max) -> None:
    scene = make()
    path = page(tmp_path, scene, name)
    open_page(browser, path, SIZE)
    got = shot(browser)
    want = reference(scene)
    c = compare(got, want)
    assert got.shape == (SIZE, SIZE, 4)
    assert c["coverage_a"] > 0.02, c
    assert c["iou"] >= iou_min, c
    assert c["mean_diff"] <= diff_max, c
    assert messages(browser) == []


def test_page_is_self_contained(tmp_path) -> None:
    path = page(tmp_path, misc3d.teapot(), "t")
    text = open(path, encoding="utf-8").read()
    # No network: no URL loads of any kind, the module inline, the mesh as base64.
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", text)
    assert "import " not in text.split('<script type="module">', 1)[1].split("\n", 3)[0]
    assert '"b64":' in text and "class Viewer" in text
    # the geometry is binary (deflated float32 / uint32), never a JSON list of numbers
    assert not re.search(r"\[(-?\d+\.\d+,){50}", text)


def test_translucent_layers_show_through(browser, tmp_path) -> None:
    """Sorted translucency: the innermost (red, alpha 0.5) nmix3 level tints the centre of the
    page's picture as it does draw_scene's."""
    scene = nmix3_scene()
    open_page(browser, page(tmp_path, scene, "n"), SIZE)
    got = shot(browser).astype(float)
    want = reference(scene).astype(float)
    # the orange cores (the inner levels seen through the outer ones) where draw_scene has them
    core = (want[..., 0] - want[..., 1]) > 60
    assert core.sum() > 100
    np.testing.assert_allclose(got[core][:, :3].mean(axis=0), want[core][:, :3].mean(axis=0),
                               atol=6)  # fmt: skip
    assert ((got[..., 0] - got[..., 1]) > 60)[core].mean() > 0.9


def expected_after_turn(scene, view: _webscene.View, R: np.ndarray) -> np.ndarray:
    """draw_scene's picture for view matrix ``R M0``, framed with the first view's plot range
    (the camera model: a drag turns the view, the framing stays)."""
    from misc3d._camera import mesh_dict as _mesh_dict

    m4 = np.eye(4)
    m4[:3, :3] = R
    rm = m4 @ view.matrix
    meshes = [o for o in misc3d._parts.scene_list(scene)]
    prep = native.render_prepare(
        [_mesh_dict(m) for m in meshes], [], [None, None, None], [], True, (1.0, 1.0), rm,
        True, 0.0,
    )  # fmt: skip
    prep.light_builtin("phong", [0.0, 0.0, 1.0])
    pic = prep.compose(True, [0.0, 0.0, 0.0, 1.0], 0.0, [1.0, 1.0, 1.0, 1.0])
    lw = max(1.0, SIZE / 600.0)
    return np.asarray(pic.raster(SIZE, SIZE, "standard", view.range, [255, 255, 255, 255], lw, None))


def drag(browser, dx: int, dy: int) -> None:
    from selenium.webdriver.common.action_chains import ActionChains

    canvas = browser.execute_script("return misc3dViewers[0].canvas;")
    # one pointer move per step (duration 0): few redraws, so a loaded machine keeps up
    ActionChains(browser, duration=0).move_to_element(canvas).click_and_hold().move_by_offset(
        dx, dy
    ).release().perform()
    browser.execute_script("misc3dViewers[0].drawNow();")


def test_mouse_drag_turns_as_the_camera_model_predicts(browser, tmp_path) -> None:
    scene = misc3d.teapot(color="red", color2="green")
    open_page(browser, page(tmp_path, scene, "drag"), SIZE)
    before = shot(browser)
    drag(browser, 100, 0)
    after = shot(browser)
    state = browser.execute_script("return misc3dViewers[0].state();")
    # 100 px right over a 400 px canvas: a turn of pi/4 about the view's y axis.
    th = math.pi * 100 / SIZE
    Ry = np.array([[math.cos(th), 0, math.sin(th)], [0, 1, 0], [-math.sin(th), 0, math.cos(th)]])
    np.testing.assert_allclose(np.reshape(state["R"], (3, 3)), Ry, atol=1e-9)
    assert compare(after, before)["iou"] < 0.9  # the picture changed
    _, view = _webscene.scene_spec(scene)
    want = expected_after_turn(scene, view, Ry)
    c = compare(after, want)
    assert c["iou"] >= 0.95 and c["mean_diff"] <= 12, c
    # and a vertical drag turns about x
    drag(browser, 0, 60)
    state = browser.execute_script("return misc3dViewers[0].state();")
    tx = math.pi * 60 / SIZE
    Rx = np.array([[1, 0, 0], [0, math.cos(tx), -math.sin(tx)], [0, math.sin(tx), math.cos(tx)]])
    np.testing.assert_allclose(np.reshape(state["R"], (3, 3)), Rx @ Ry, atol=1e-9)
    drag(browser, 0, -60)
    drag(browser, -100, 0)
    back = shot(browser)
    np.testing.assert_allclose(
        np.reshape(browser.execute_script("return misc3dViewers[0].state().R;"), (3, 3)),
        np.eye(3), atol=1e-9,
    )  # fmt: skip
    assert np.abs(back.astype(int) - before.astype(int)).mean() < 0.5


def test_wheel_zoom_and_bbox(browser, tmp_path) -> None:
    scene = misc3d.teapot()
    open_page(browser, page(tmp_path, scene, "box", bbox=True), SIZE)
    boxed = shot(browser)
    plain = reference(scene)
    # the box and its labels add dark pixels outside the teapot
    dark = (boxed[..., :3].max(axis=-1) < 80) & (plain[..., :3].min(axis=-1) > 250)
    assert dark.sum() > 300
    browser.execute_script(
        "const c = misc3dViewers[0].canvas; c.dispatchEvent(new WheelEvent('wheel', "
        "{deltaY: -400, bubbles: true, cancelable: true})); misc3dViewers[0].drawNow();"
    )
    zoom = browser.execute_script("return misc3dViewers[0].state().zoom;")
    assert zoom == pytest.approx(math.exp(0.0015 * 400))
    bigger = shot(browser)
    from webpage import mask

    assert mask(bigger).sum() > 1.3 * mask(boxed).sum()


def test_empty_scene_is_an_error(tmp_path) -> None:
    empty = misc3d.Triangles3D(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    with pytest.raises(ValueError, match="scene: nothing to draw"):
        misc3d.export_scene(empty, str(tmp_path / "e.html"))
    with pytest.raises(ValueError, match="scene: nothing to draw"):
        misc3d.export_scene([], str(tmp_path / "e.html"))


def test_nan_vertices(browser, tmp_path) -> None:
    # A user's mesh with NaN vertices is refused when it is made ...
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0]], dtype=float)
    f = np.array([[0, 1, 2], [1, 2, 3]])
    with pytest.raises(ValueError, match="vertices must be finite"):
        misc3d.Triangles3D(v, f)
    # ... and point sets (which take NaN) draw what they can, with a warning on the page.
    q = quakes_scene()
    pos = q.positions.copy()
    pos[::2] = np.nan
    pts = misc3d.Points3D(pos, q.colors, radius=0.25)
    with pytest.warns(RuntimeWarning, match="500 points that are not finite"):
        path = page(tmp_path, pts, "nan")
    open_page(browser, path, SIZE)
    got = shot(browser)
    from webpage import mask

    assert mask(got).mean() > 0.005
    assert any("not finite" in m for m in messages(browser))
    # native output with NaN vertices (the unchecked path): their triangles are left out
    t = misc3d.Triangles3D._trusted(
        v, f.astype(np.int32), None, color=misc3d._colors.to_rgba("red"), color2=None,
        alpha=1.0, fill=True, col_mesh=None, smooth=0, material="default",
    )  # fmt: skip
    _, view = _webscene.scene_spec(misc3d.teapot())
    spec, notes = _webscene.mesh_spec(t, view, 0)
    assert spec["n_triangles"] == 1 and "1 vertices that are not finite" in notes[0]


def test_over_the_buffer_limit(browser, tmp_path, monkeypatch) -> None:
    # Python refuses a buffer over the browsers' limit, naming the mesh and what to do ...
    monkeypatch.setattr(_webscene, "MAX_BUFFER_BYTES", 10_000)
    with pytest.raises(ValueError, match=r"mesh 0's positions needs .* browsers take at most"):
        misc3d.export_scene(misc3d.teapot(), str(tmp_path / "big.html"))
    monkeypatch.undo()
    # ... and a browser whose limit is lower leaves the mesh out with a message on the
    # canvas, drawing the rest (never a silent blank canvas).
    path = page(tmp_path, [misc3d.teapot(), quakes_scene()], "limit")
    script = browser.execute_cdp_cmd(
        "Page.addScriptToEvaluateOnNewDocument",
        {"source": "globalThis.MISC3D_MAX_BUFFER_BYTES = 30000;"},
    )
    try:
        open_page(browser, path, SIZE)
        msgs = messages(browser)
        assert any("mesh 0's triangles needs 45012 bytes" in m for m in msgs), msgs
        text = browser.execute_script("return misc3dViewers[0].msgEl.textContent;")
        assert "left out" in text
        from webpage import mask

        assert mask(shot(browser)).mean() > 0.005  # the points are drawn
    finally:
        browser.execute_cdp_cmd(
            "Page.removeScriptToEvaluateOnNewDocument", {"identifier": script["identifier"]}
        )


def test_touch_turns_and_pinch_zooms(browser, tmp_path) -> None:
    open_page(browser, page(tmp_path, misc3d.teapot(), "touch"), SIZE)
    rect = browser.execute_script(
        "const r = misc3dViewers[0].canvas.getBoundingClientRect(); return [r.left, r.top];"
    )
    cx, cy = rect[0] + SIZE / 2, rect[1] + SIZE / 2

    def touch(kind: str, pts: list[tuple[float, float]]) -> None:
        browser.execute_cdp_cmd(
            "Input.dispatchTouchEvent",
            {"type": kind, "touchPoints": [{"x": x, "y": y, "id": i} for i, (x, y) in
                                           enumerate(pts)]},
        )  # fmt: skip

    touch("touchStart", [(cx, cy)])
    for k in range(1, 6):
        touch("touchMove", [(cx + 20 * k, cy)])
    touch("touchEnd", [])
    browser.execute_script("misc3dViewers[0].drawNow();")
    state = browser.execute_script("return misc3dViewers[0].state();")
    th = math.pi * 100 / SIZE
    Ry = np.array([[math.cos(th), 0, math.sin(th)], [0, 1, 0], [-math.sin(th), 0, math.cos(th)]])
    np.testing.assert_allclose(np.reshape(state["R"], (3, 3)), Ry, atol=1e-9)
    # two fingers spreading from 40 to 120 px apart: a pinch zooms by 3
    touch("touchStart", [(cx - 20, cy), (cx + 20, cy)])
    for k in range(1, 5):
        touch("touchMove", [(cx - 20 - 10 * k, cy), (cx + 20 + 10 * k, cy)])
    touch("touchEnd", [])
    zoom = browser.execute_script("return misc3dViewers[0].state().zoom;")
    assert zoom == pytest.approx(3.0, rel=0.02)


def test_resizes_with_its_container(browser, tmp_path) -> None:
    open_page(browser, page(tmp_path, misc3d.teapot(), "resize"), SIZE)
    browser.execute_script("misc3dViewers[0].box.style.width = '600px';")
    from webpage import wait_for

    wait_for(browser, "misc3dViewers[0].canvas.width === 600")
    pic = shot(browser)
    assert pic.shape == (SIZE, 600, 4)
    from webpage import mask

    cols = np.flatnonzero(mask(pic).any(axis=0))
    # the scene stays centred in the wider canvas (draw_scene's framing: the shorter side)
    assert abs((cols.min() + cols.max()) / 2 - 300) < 15
