"""The viewer against misc3d itself: misc3d's painted polygons (``reference/render/*.csv.gz``:
projected triangles in painter's order with their lit fill colours) are rasterised here with
PIL, independently of the viewer, and compared with the viewer's offscreen screenshot of the
same scene and camera. Tolerances: silhouettes agree on >= 96 % of their union (IoU: PIL paints
without anti-aliasing and a one-pixel band around a 140 px disc is 3 % of it), and the
mean colour difference over the common area is below 6/255 per channel (per-triangle lighting
is the same formula; MSAA edges and misc3d's polygon borders account for the rest)."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageDraw

import misc3d
from conftest import REFERENCE, soup_mesh
from misc3d import view as mview

S = 240
BG = (128, 128, 128)


def _misc3d_picture(name: str) -> np.ndarray:
    ref = REFERENCE / "render"
    usr = json.loads((ref / "render_reference.json").read_text())[name]["par_usr"]
    img = Image.new("RGB", (S, S), BG)
    draw = ImageDraw.Draw(img)
    with gzip.open(ref / f"{name}.csv.gz", "rt") as f:
        next(f)
        for line in f:
            t = line.strip().split(",")
            if t[7] in ("NA", ""):
                continue
            xy = [float(v) for v in t[:6]]
            pts = [
                (
                    (xy[2 * k] - usr[0]) / (usr[1] - usr[0]) * S,
                    (usr[3] - xy[2 * k + 1]) / (usr[3] - usr[2]) * S,
                )
                for k in range(3)
            ]
            draw.polygon(pts, fill=t[7][:7])
    return np.asarray(img, dtype=np.int16)


def _viewer_picture(scene: object, screen: object, scale: bool, tmp: Path) -> np.ndarray:
    v = mview.draw_scene_view(scene, screen=screen, scale=scale, col_bg="#808080")
    try:
        p = v.screenshot(tmp / "v.png", S, S)
    finally:
        v.close()
    return np.asarray(Image.open(p).convert("RGB"), dtype=np.int16)


def _fg(img: np.ndarray) -> np.ndarray:
    """The pixels that differ from the background by more than 10/255 in some channel."""
    return np.abs(img.astype(np.int16) - BG).max(axis=2) > 10


def _inner(fg: np.ndarray) -> np.ndarray:
    """``fg`` less its edge pixels (where MSAA blends with the background)."""
    inner = fg.copy()
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        inner &= np.roll(fg, (dy, dx), axis=(0, 1))
    return inner


def _assert_agree(
    name: str, want: np.ndarray, got: np.ndarray, tmp_path: Path, min_iou: float, max_diff: float
) -> None:
    """The two pictures' silhouettes agree (IoU >= ``min_iou``) and so do their mean colours
    inside both silhouettes, away from the edges (<= ``max_diff`` per channel); both pictures
    are saved to ``tmp_path`` when they do not."""
    fg_w, fg_g = _fg(want), _fg(got)
    iou = (fg_w & fg_g).sum() / (fg_w | fg_g).sum()
    inner = _inner(fg_w & fg_g)
    mean_diff = np.abs(want[inner].astype(np.int16) - got[inner]).mean(axis=0)
    if iou < min_iou or mean_diff.max() > max_diff:
        Image.fromarray(want.astype(np.uint8)).save(tmp_path / "want.png")
        Image.fromarray(got.astype(np.uint8)).save(tmp_path / "viewer.png")
    assert iou >= min_iou, f"{name}: silhouette IoU {iou:.4f} (pictures in {tmp_path})"
    assert mean_diff.max() <= max_diff, f"{name}: mean colour difference {mean_diff} (in {tmp_path})"


def _teapot() -> misc3d.Triangles3D:
    t = misc3d.datasets.teapot()
    return misc3d.Triangles3D(t.vertices, t.faces, color="red", color2="green")


CASES = {
    "teapot_default": (_teapot, [("y", -30), ("x", 40)], False),
    "ball20_corner_red_white": (
        lambda: soup_mesh("c_ball_len20_corner_masked.csv", color="red", color2="white"),
        [("x", 290), ("y", -20)],
        True,
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_viewer_matches_misc3d_polygons(
    name: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")
    make, screen, scale = CASES[name]
    want = _misc3d_picture(name)
    got = _viewer_picture(make(), screen, scale, tmp_path)
    _assert_agree(name, want, got, tmp_path, min_iou=0.96, max_diff=6)


def _volcano() -> misc3d.Triangles3D:
    z = 2 * misc3d.datasets.volcano()
    nx, ny = z.shape
    x, y = np.meshgrid(10.0 * np.arange(1, nx + 1), 10.0 * np.arange(1, ny + 1), indexing="ij")
    v = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    ids = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = ids[:-1, :-1], ids[1:, :-1], ids[1:, 1:], ids[:-1, 1:]
    f = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )
    return misc3d.Triangles3D(v, f.astype(np.int32), color="#00CD00")


def _nested() -> list[misc3d.Triangles3D]:
    outer = soup_mesh("d_nmix3_len40_level3_0.125.csv", color="yellow", alpha=0.35)
    v = np.asarray(outer.vertices)
    c = v.mean(axis=0)
    inner = misc3d.Triangles3D(c + 0.6 * (v - c), np.asarray(outer.faces), color="red")
    return [inner, outer]


SOFT = {
    "ball": lambda: soup_mesh("a_ball_len20.csv", color="red"),
    "teapot": lambda: misc3d.Triangles3D(
        _teapot().vertices, _teapot().faces, color="red", color2="green"
    ),
    "volcano": _volcano,
    "nested_nmix3_alpha": _nested,
}


@pytest.mark.parametrize("name", sorted(SOFT))
def test_viewer_agrees_with_the_software_renderer(
    name: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Same scene, same default camera: the viewer's screenshot and draw_scene's picture agree
    in silhouette (IoU >= 0.97) and colour (mean difference <= 8/255 per channel inside)."""
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")
    scene = SOFT[name]()
    soft = misc3d.draw_scene(scene, width=S, height=S, col_bg="#808080").to_numpy()
    soft = soft[..., :3].astype(np.int16)
    got = _viewer_picture(scene, None, True, tmp_path)
    _assert_agree(name, soft, got, tmp_path, min_iou=0.97, max_diff=8)


def test_viewer_perspective_and_depth_cueing_match_misc3d(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """drawScene's example 4 (the volcano with ``perspective = TRUE``): the viewer's perspective
    camera (eye at ``1 / distance``, ``x / (1/d - z)``, the plot range refitted to the projected
    box) puts the surface where misc3d's polygons are (IoU >= 0.96), and its ``depth = 0.4``
    cueing gives misc3d's colours (mean difference <= 8/255 per channel inside)."""
    monkeypatch.setenv("MISC3D_VIEW", "offscreen")
    name = "volcano_persp_depth0.4"
    want = _misc3d_picture(name)
    z = 2 * misc3d.datasets.volcano()
    x = 10.0 * np.arange(1, z.shape[0] + 1)
    y = 10.0 * np.arange(1, z.shape[1] + 1)
    vtri = misc3d.surface_triangles(x, y, z, color="green3")
    screen = [("x", 40), ("y", -40), ("z", -135)]
    v = mview.draw_scene_view(vtri, screen=screen, scale=False, perspective=True, col_bg="#808080")
    try:
        got = np.asarray(Image.open(v.screenshot(tmp_path / "v.png", S, S)).convert("RGB"))
    finally:
        v.close()
    got = got.astype(np.int16)
    fg_w, fg_g = _fg(want), _fg(got)
    iou = (fg_w & fg_g).sum() / (fg_w | fg_g).sum()
    if iou < 0.96:
        Image.fromarray(want.astype(np.uint8)).save(tmp_path / "misc3d.png")
        Image.fromarray(got.astype(np.uint8)).save(tmp_path / "viewer.png")
    assert iou >= 0.96, f"{name}: silhouette IoU {iou:.4f} (pictures in {tmp_path})"
    # depth = 0.4 blends towards col.bg (misc3d's "transparent" = white): compare the colours
    # inside both silhouettes, away from edges
    v = mview.draw_scene_view(
        vtri, screen=screen, scale=False, perspective=True, depth=0.4, col_bg="white"
    )
    try:
        cued = np.asarray(Image.open(v.screenshot(tmp_path / "c.png", S, S)).convert("RGB"))
    finally:
        v.close()
    inner = _inner(fg_w & fg_g)
    diff = np.abs(want[inner] - cued.astype(np.int16)[inner]).mean(axis=0)
    if diff.max() > 8:
        Image.fromarray(cued).save(tmp_path / "viewer_depth.png")
        Image.fromarray(want.astype(np.uint8)).save(tmp_path / "misc3d.png")
    assert diff.max() <= 8, f"depth cueing: mean colour difference {diff} (in {tmp_path})"
    # and without perspective the silhouette differs: the test can tell the two apart
    v = mview.draw_scene_view(vtri, screen=screen, scale=False, col_bg="#808080")
    try:
        flat = np.asarray(Image.open(v.screenshot(tmp_path / "o.png", S, S)).convert("RGB"))
    finally:
        v.close()
    fg_o = _fg(flat)
    assert (fg_w & fg_o).sum() / (fg_w | fg_o).sum() < iou - 0.02
