"""Issue 29: ``engine="view"`` honours draw_scene's view arguments (r_mat, limits, aspect,
width/height, file, lighting): the viewer's first view (offscreen, on lavapipe) has the
silhouette of the standard engine's picture of the same call."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

import misc3d

X = np.linspace(-2, 2, 24)


@pytest.fixture
def offscreen(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")
    if not getattr(misc3d._misc3d, "HAS_VIEWER", False):
        pytest.fail("this build has no viewer")


def ball(**kw: object) -> misc3d.Triangles3D:
    out = misc3d.contour3d(lambda x, y, z: x**2 + y**2 + z**2, 4, X, X, X, engine="none", **kw)  # type: ignore[arg-type]
    assert isinstance(out, misc3d.Triangles3D)
    return out


def _rgb(a: np.ndarray) -> np.ndarray:
    rgb = a[..., :3].astype(np.float64)
    if a.shape[-1] == 4:  # composite over white
        al = a[..., 3:4] / 255.0
        rgb = rgb * al + 255.0 * (1 - al)
    return rgb


def silhouette(a: np.ndarray) -> np.ndarray:
    return np.abs(_rgb(a) - 255.0).max(axis=-1) > 40


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def rot_x(deg: float) -> np.ndarray:
    t = np.radians(deg)
    m = np.eye(4)
    m[1:3, 1:3] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
    return m


CASES = {
    "r_mat": dict(r_mat=rot_x(35)),
    "limits": dict(xlim=(-5, 2), ylim=(-2, 6), zlim=(-2, 2)),
    "aspect": dict(aspect=(1, 0.4)),
    "all": dict(r_mat=rot_x(-20), xlim=(-3, 4), zlim=(-4, 2), aspect=(0.7, 0.5), scale=True),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_view_engine_first_view_has_the_standard_silhouette(offscreen: None, tmp_path: Path, case: str) -> None:
    b = ball(color="red")
    common = dict(CASES[case], screen={"z": 30, "x": -50}, width=200, height=150, col_bg="white")
    std = np.asarray(misc3d.draw_scene(b, engine="standard", **common))  # type: ignore[arg-type]
    shot = tmp_path / f"{case}.png"
    v = misc3d.draw_scene(b, engine="view", file=shot, **common)  # type: ignore[arg-type]
    try:
        assert isinstance(v, misc3d.Viewer)
        with PILImage.open(shot) as im:
            assert im.size == (200, 150)
            got = np.asarray(im.convert("RGBA"))
    finally:
        v.close()
    s_std, s_view = silhouette(std), silhouette(got)
    assert s_std.sum() > 2000
    score = iou(s_std, s_view)
    assert score > 0.95, f"{case}: silhouettes overlap {score:.3f}"
    # and the arguments matter: the default view has another silhouette
    plain = np.asarray(misc3d.draw_scene(b, engine="standard", screen={"z": 30, "x": -50}, width=200, height=150, col_bg="white"))
    assert iou(silhouette(plain), s_std) < 0.9


def test_view_engine_evaluates_other_lighting_functions_on_the_cpu(offscreen: None, tmp_path: Path) -> None:
    b = ball(color="orange")
    common = dict(screen={"x": -40}, width=160, height=160, col_bg="white", lighting=misc3d.persp_lighting, light=(1, 1, 1))
    std = np.asarray(misc3d.draw_scene(b, engine="standard", **common))  # type: ignore[arg-type]
    shot = tmp_path / "persp.png"
    v = misc3d.draw_scene(b, engine="view", file=shot, **common)  # type: ignore[arg-type]
    v.close()
    with PILImage.open(shot) as im:
        got = np.asarray(im.convert("RGBA"))
    inner = silhouette(std) & silhouette(got)
    # erode by one pixel: the edges are anti-aliased differently
    core = inner & np.roll(inner, 1, 0) & np.roll(inner, -1, 0) & np.roll(inner, 1, 1) & np.roll(inner, -1, 1)
    diff = np.abs(_rgb(std)[core] - _rgb(got)[core]).max(axis=-1)
    assert np.median(diff) < 6 and np.percentile(diff, 95) < 30, (np.median(diff), np.percentile(diff, 95))
    # a user's function works too; a bad result is refused with the reason
    def flat_blue(normals: np.ndarray, *_: object) -> np.ndarray:
        return np.tile([0.0, 0.0, 1.0, 1.0], (len(normals), 1))

    v = misc3d.draw_scene(b, engine="view", lighting=flat_blue, file=tmp_path / "blue.png", width=64, height=64)
    v.close()
    with PILImage.open(tmp_path / "blue.png") as im:
        px = np.asarray(im.convert("RGB")).reshape(-1, 3)
    assert ((px[:, 2] > 240) & (px[:, 0] < 10)).sum() > 500
    with pytest.raises(ValueError, match=r"lighting: the lighting function must return an \(\d+, 4\)"):
        misc3d.draw_scene(b, engine="view", lighting=lambda n, *a: np.zeros((len(n), 3)))


def test_view_engine_width_height_and_file_checks(offscreen: None, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="file: unsupported file type '.svg' for the viewer"):
        misc3d.draw_scene(ball(), engine="view", file=tmp_path / "x.svg")
    assert not (tmp_path / "x.svg").exists()
    with pytest.raises(ValueError, match="width: must lie in"):
        misc3d.draw_scene(ball(), engine="view", width=0)
