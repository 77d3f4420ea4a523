"""The browser viewer's scene serialisation and the widget's Python side (no browser)."""

from __future__ import annotations

import numpy as np
import pytest

import misc3d
from misc3d import _webscene


def model_to_view(spec: dict, p: np.ndarray) -> np.ndarray:
    K = np.reshape(spec["view"]["matrix"], (4, 4))
    return p.astype(np.float64) @ K[:3, :3].T + K[:3, 3]


def test_view_is_draw_scenes() -> None:
    t = misc3d.teapot()
    spec, view = _webscene.scene_spec(t, screen={"z": 10, "x": -30})
    img = misc3d.draw_scene(t, screen={"z": 10, "x": -30}, width=64, height=64)
    M0 = img.transform.T  # draw_scene returns t(rot.mat)
    np.testing.assert_allclose(view.matrix, M0, atol=1e-12)
    pos = spec["meshes"][0]["positions"]
    data = np.asarray(t.vertices, dtype=np.float64)
    want = data @ M0[:3, :3].T + M0[:3, 3]
    np.testing.assert_allclose(model_to_view(spec, pos), want, atol=1e-5)
    # the plot range is draw_scene's
    assert spec["view"]["range"] == list(img._ctx["range"])


def test_buffers_are_binary_and_laid_out_by_smooth_and_colours() -> None:
    t = misc3d.teapot()
    n = len(t)
    spec, _ = _webscene.scene_spec(t)
    m = spec["meshes"][0]
    assert m["positions"].dtype == np.float32 and m["positions"].shape == (1976, 3)
    assert m["indices"].dtype == np.uint32 and m["indices"].shape == (n, 3)
    assert m["colors"] is None and m["normals"] is None and m["smooth_mode"] == 0
    # per-face colours, flat: three vertices per triangle, each with its face's colour
    cols = misc3d.rainbow(n)
    spec, _ = _webscene.scene_spec(t.update(color=cols, alpha=0.5))
    m = spec["meshes"][0]
    assert m["indices"] is None and m["positions"].shape == (3 * n, 3)
    assert m["colors"].dtype == np.uint8 and m["colors"].shape == (3 * n, 4)
    rgba = misc3d._colors.to_rgba(cols)
    np.testing.assert_array_equal(m["colors"][3 * 7], np.floor(255 * rgba[7] * [1, 1, 1, 0.5] + 0.5))
    assert m["translucent"]
    # smooth 2: indexed, vertex normals and the mean colour of the faces around each vertex
    spec, _ = _webscene.scene_spec(t.update(color=cols, smooth=2))
    m = spec["meshes"][0]
    assert m["indices"] is not None and m["normals"].shape == (1976, 3)
    assert m["colors"].shape == (1976, 4) and m["smooth_mode"] == 2
    faces0 = np.flatnonzero((t.faces == 0).any(axis=1))
    want = np.floor(np.floor(255 * rgba[faces0, :3] + 0.5).mean(axis=0) + 0.5)
    np.testing.assert_array_equal(m["colors"][0, :3], want)
    # smooth 1: per-face normals (mean of the vertex normals in view space), unit length
    # once turned to view coordinates
    spec, _ = _webscene.scene_spec(t.update(smooth=1))
    m = spec["meshes"][0]
    assert m["positions"].shape == (3 * n, 3) and m["normals"].shape == (3 * n, 3)
    K = np.reshape(spec["view"]["matrix"], (4, 4))[:3, :3]
    nv = m["normals"].astype(np.float64) @ np.linalg.inv(K)  # K^-T n as rows
    np.testing.assert_allclose(np.linalg.norm(nv, axis=1), 1.0, atol=1e-4)


def test_points_and_bbox() -> None:
    q = misc3d.datasets.quakes()
    p = misc3d.Points3D(np.c_[q["long"], q["lat"], -q["depth"]], [[1, 0, 0, 1]], radius=2.0)
    spec, view = _webscene.scene_spec(p, bbox=True)
    s = spec["points"][0]
    assert s["positions"].dtype == np.float32 and len(s["positions"]) == 1000
    assert s["colors"] is None and s["color"] == [1.0, 0.0, 0.0, 1.0]
    assert s["radius_view"] == pytest.approx(2.0 * abs(np.linalg.det(view.matrix[:3, :3])) ** (1 / 3))
    ticks = spec["bbox"]["ticks"]
    # depth -680..-40: ticks every 100 (R's pretty), labels in data units
    assert [t[1] for t in ticks[2]] == ["-600", "-500", "-400", "-300", "-200", "-100"]
    z = np.array([t[0] for t in ticks[2]])
    np.testing.assert_allclose(z / view.factor + view.center[2], [-600, -500, -400, -300, -200, -100])


def test_bad_arguments() -> None:
    t = misc3d.teapot()
    with pytest.raises(ValueError, match="lighting: the browser viewer lights with phong"):
        _webscene.scene_spec(t, lighting=misc3d.persp_lighting)
    with pytest.raises(ValueError, match="depth: must lie in"):
        _webscene.scene_spec(t, depth=2)
    with pytest.raises(TypeError, match="bbox: expected True or False"):
        _webscene.scene_spec(t, bbox="yes")
    with pytest.raises(TypeError, match="scene: expected a Triangles3D"):
        _webscene.scene_spec([t, 3])
    with pytest.raises(TypeError, match="view options are for .html"):
        misc3d.export_scene(t, "/tmp/x.ply", bbox=True)


def test_widget_without_a_browser() -> None:
    w = misc3d.widget(misc3d.teapot(), height=250)
    assert type(w).__name__ == "SceneWidget" and w.height == 250
    m = w.scene["meshes"][0]
    assert isinstance(m["positions"], memoryview) and m["positions"].nbytes == 1976 * 12
    assert isinstance(m["indices"], memoryview) and m["indices"].nbytes == 3751 * 12
    bundle = w._repr_mimebundle_()
    data = bundle[0] if isinstance(bundle, tuple) else bundle
    assert "application/vnd.jupyter.widget-view+json" in data and "image/png" in data
    assert w.add(misc3d.teapot(color="blue").translate(3, 0, 0)) is w
    assert len(w.scene["meshes"]) == 2 and w.scene["meshes"][1]["index"] == 1
    assert w.scene["view"] == misc3d.widget(misc3d.teapot()).scene["view"]
    with pytest.raises(RuntimeError, match="no browser view of this widget answered"):
        w.screenshot(timeout=0.2)
    # engine="notebook" for draw_scene, contour3d and parametric3d
    assert type(misc3d.draw_scene(misc3d.teapot(), engine="notebook")).__name__ == "SceneWidget"
    x = np.linspace(-1, 1, 12)
    c = misc3d.contour3d(lambda a, b, d: a**2 + b**2 + d**2, 0.5, x, x, x, engine="notebook")
    assert type(c).__name__ == "SceneWidget" and c.scene["meshes"][0]["n_triangles"] > 100
    ps = misc3d.parametric3d(lambda u, v: np.cos(u) * np.sin(v), lambda u, v: np.sin(u) * np.sin(v),
                             lambda u, v: np.cos(v), umin=0, umax=2 * np.pi, vmin=0, vmax=np.pi,
                             engine="notebook")  # fmt: skip
    assert type(ps).__name__ == "SceneWidget"
    # add=True adds to the last widget
    last = misc3d.widget(misc3d.teapot())
    assert misc3d.widget(misc3d.teapot(), add=True) is last and len(last.scene["meshes"]) == 2


def test_slices_widget_redraws() -> None:
    x = np.linspace(-1, 1, 48)
    v = np.exp(-(x[:, None, None] ** 2 + x[None, :, None] ** 2 + x[None, None, :] ** 2))
    v4 = np.stack([v, 0.5 * v], axis=-1)
    p = misc3d.slices3d(v4, v4, engine="notebook", rlim2=(0.5, 1), width=300)
    assert list(p.sliders) == ["i", "j", "k", "t", "alpha"]
    first = p.image().to_numpy().copy()
    assert p.canvas.width == 300 and len(p.canvas.rgba) == 4 * p.canvas.width * p.canvas.height
    p.set(i=5, t=1, alpha=0.2)
    assert p.sliders["i"].value == 5 and len(p.redraw_ms) == 2
    assert np.abs(p.image().to_numpy().astype(int) - first).max() > 50
    p.sliders["k"].value = 3  # a slider move redraws
    assert len(p.redraw_ms) == 3
    with pytest.raises(ValueError, match="set: unknown sliders"):
        p.set(q=1)
