"""draw_scene against misc3d: the view matrix, every painted polygon (projected coordinates,
painter's order, colour after lighting and depth cueing) from ``reference/render/``, and our
picture against misc3d's polygons painted by an independent painter (PIL)."""

from __future__ import annotations

import csv
import gzip
import json
from functools import cache
from typing import Any

import numpy as np
import pytest

import misc3d
from conftest import REFERENCE
from fields import nmix3
from imagecmp import image_diff, over_white
from misc3d import datasets
from misc3d._colors import to_rgba

RENDER = REFERENCE / "render"
MESHES = REFERENCE / "meshes"


@cache
def ref_json() -> dict[str, Any]:
    return json.loads((RENDER / "render_reference.json").read_text())  # type: ignore[no-any-return]


def _hex(s: str) -> list[int]:
    if s == "NA":
        return [0, 0, 0, 0]
    if not s.startswith("#"):
        return [int(round(255 * c)) for c in to_rgba(s)[0]]
    s = s.lstrip("#")
    if len(s) == 6:
        s += "FF"
    return [int(s[i : i + 2], 16) for i in range(0, 8, 2)]


@cache
def ref_polygons(name: str) -> dict[str, np.ndarray]:
    with gzip.open(RENDER / f"{name}.csv.gz", "rt") as fh:
        rows = list(csv.DictReader(fh))
    xy = np.array([[float(r[k]) for k in ("x1", "y1", "x2", "y2", "x3", "y3")] for r in rows])
    z = np.array([float(r["zmean"]) for r in rows])
    fill = np.array([_hex(r["col_fill"]) for r in rows], dtype=np.int64)
    mesh = np.array([_hex(r["col_mesh"]) for r in rows], dtype=np.int64)
    return {"xy": xy, "zmean": z, "fill": fill, "mesh": mesh}


def soup(name: str) -> np.ndarray:
    a = np.loadtxt(MESHES / name, delimiter=",", skiprows=1)
    return a.reshape(-1, 3, 3)


def terrain_w(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> list[str]:
    """The colour function of contour3d's Example 1 (terrain colours of
    sin x + cos 2y sin 5z at the triangle centroids)."""
    v = np.sin(x) + np.cos(2 * y) * np.sin(5 * z)
    lo, hi = v.min(), v.max()
    n = 100
    i = np.clip(np.ceil(n * (v - lo) / (hi - lo)), 1, n).astype(int)
    pal = misc3d.terrain_colors(n)
    return [pal[k - 1] for k in i]


def binorm(material: str = "default") -> misc3d.Triangles3D:
    x = np.linspace(-2, 2, 30)
    return misc3d.surface_triangles(
        x, x, lambda x, y: 2 * np.exp(-0.5 * (x**2 + y**2)), material=material
    )


def teapot() -> misc3d.Triangles3D:
    return datasets.teapot("red", "green")


TEAPOT_VIEW = {"screen": [("y", -30), ("x", 40)], "scale": False}


def scene(name: str) -> tuple[Any, dict[str, Any]]:
    """The scene and draw_scene arguments of each reference (see reference/README.md)."""
    if name == "ball20_default":
        s = soup("a_ball_len20.csv")
        return misc3d.make_triangles(s[:, 0], s[:, 1], s[:, 2], color="white"), {}
    if name == "ball20_colorfun":
        s = soup("a_ball_len20.csv")
        return misc3d.make_triangles(s[:, 0], s[:, 1], s[:, 2], color=terrain_w), {}
    if name == "ball20_corner_red_white":
        s = soup("c_ball_len20_corner_masked.csv")
        t = misc3d.make_triangles(s[:, 0], s[:, 1], s[:, 2], color="red", color2="white")
        return t, {"screen": [("x", 290), ("y", -20)]}
    if name.startswith("binorm_") and name.endswith("_light.5.5.1"):
        mat = name[len("binorm_") : -len("_light.5.5.1")]
        return binorm(mat), {"light": (0.5, 0.5, 1)}
    if name == "binorm_perspLighting":
        return binorm(), {"light": (0.5, 0.5, 1), "lighting": misc3d.persp_lighting}
    if name == "volcano_persp_depth0.4":
        z = 2 * datasets.volcano()
        x = 10.0 * np.arange(1, z.shape[0] + 1)
        y = 10.0 * np.arange(1, z.shape[1] + 1)
        v = misc3d.surface_triangles(x, y, z, color="green3")
        kw = {"screen": [("x", 40), ("y", -40), ("z", -135)], "scale": False}
        return v, {**kw, "perspective": True, "depth": 0.4}
    if name == "teapot_default":
        return teapot(), dict(TEAPOT_VIEW)
    if name.startswith("teapot_metal_heat_smooth"):
        k = int(name[-1])
        t = teapot().update(material="metal", color2=misc3d.heat_colors(3751), smooth=k)
        return t, dict(TEAPOT_VIEW)
    if name == "teapot_wire":
        return teapot(), {**TEAPOT_VIEW, "fill": False}
    raise KeyError(name)


SCENES = [
    "ball20_default",
    "ball20_colorfun",
    "ball20_corner_red_white",
    "binorm_default_light.5.5.1",
    "binorm_dull_light.5.5.1",
    "binorm_shiny_light.5.5.1",
    "binorm_metal_light.5.5.1",
    "binorm_perspLighting",
    "volcano_persp_depth0.4",
    "teapot_default",
    "teapot_metal_heat_smooth1",
    "teapot_metal_heat_smooth2",
    "teapot_wire",
]


@cache
def rendered(name: str, size: int = 96) -> misc3d.Image:
    s, kw = scene(name)
    return misc3d.draw_scene(s, width=size, height=size, **kw)


@pytest.mark.parametrize("name", SCENES)
def test_view_matrix(name: str) -> None:
    ref = np.array(ref_json()[name]["returned_matrix_t_rot"])
    img = rendered(name)
    assert img.transform is not None
    np.testing.assert_allclose(img.transform, ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", SCENES)
def test_polygons(name: str) -> None:
    """Every polygon misc3d paints, in its order, to 1e-9; colours to 1/255."""
    ref = ref_polygons(name)
    ours = {k: np.asarray(v) for k, v in rendered(name)._picture.polygons().items()}
    n = len(ref["zmean"])
    assert len(ours["zmean"]) == n == ref_json()[name]["n_polygons"]
    # Painter's order: the same sequence of mean depths.
    np.testing.assert_allclose(ours["zmean"], ref["zmean"], rtol=0, atol=1e-9)
    # Same polygons; triangles with (nearly) equal depth may swap, so match on a sort key.
    def order(d: dict[str, np.ndarray]) -> np.ndarray:
        keys = [np.round(d["xy"][:, k], 7) for k in range(5, -1, -1)]
        return np.lexsort([*keys, np.round(d["zmean"], 9)])

    io, ir = order(ours), order(ref)
    np.testing.assert_allclose(ours["xy"][io], ref["xy"][ir], rtol=0, atol=1e-9)
    fo, fr = ours["fill"][io].astype(np.int64), ref["fill"][ir]
    if ref["fill"][:, 3].any():
        assert np.abs(fo - fr).max() <= 1, f"fill colours differ by {np.abs(fo - fr).max()}"
    else:
        # A wire frame: no fill, black lines.
        assert (fo[:, 3] == 0).all()
        mo = ours["mesh"][io].astype(np.int64)
        assert np.abs(mo - ref["mesh"][ir]).max() <= 1


def paint_reference(name: str, size: int) -> np.ndarray:
    """misc3d's polygons painted in misc3d's order by PIL (filled and outlined in the fill
    colour, like R's ``polygon(col = ., border = .)``), over white, framed like the standard
    engine: ``par("usr")`` fills the picture."""
    from PIL import Image as PILImage
    from PIL import ImageDraw

    ref = ref_polygons(name)
    usr = ref_json()[name]["par_usr"]
    lo, hi = usr[0], usr[1]
    s = size / (hi - lo)
    im = PILImage.new("RGBA", (size, size), (255, 255, 255, 255))
    dr = ImageDraw.Draw(im, "RGBA")
    for xy, f, m in zip(ref["xy"], ref["fill"], ref["mesh"]):
        pts = [((xy[2 * k] - lo) * s, (hi - xy[2 * k + 1]) * s) for k in range(3)]
        fill = tuple(int(c) for c in f) if f[3] else None
        dr.polygon(pts, fill=fill, outline=tuple(int(c) for c in m) if m[3] else None)
    return np.asarray(im)


@pytest.mark.parametrize(
    "name",
    [
        "teapot_default",
        "binorm_metal_light.5.5.1",
        "volcano_persp_depth0.4",
        "teapot_metal_heat_smooth2",
        "ball20_corner_red_white",
    ],
)
def test_picture_matches_independent_painter(name: str) -> None:
    """Our picture of the scene against misc3d's own polygons painted by PIL: the same
    silhouette and colours except along edges (anti-aliasing, painter vs z-buffer)."""
    size = 200
    s, kw = scene(name)
    ours = misc3d.draw_scene(s, width=size, height=size, **kw).to_numpy()
    flat = over_white(ours)
    flat[..., 3] = 255
    ours = np.rint(flat).astype(np.uint8)
    theirs = paint_reference(name, size)
    bad = image_diff(ours, theirs, tol=40)
    assert bad.mean() < 0.02, f"{bad.mean():.2%} of pixels differ"
    # Coverage (non-background) agrees within 2 % of the drawn area.
    cov_ours = (np.abs(ours[..., :3].astype(int) - 255).max(axis=-1) > 0).sum()
    cov_ref = (np.abs(theirs[..., :3].astype(int) - 255).max(axis=-1) > 0).sum()
    assert abs(cov_ours - cov_ref) / cov_ref < 0.02


def test_smooth_levels_multiply_polygons() -> None:
    assert len(rendered("teapot_metal_heat_smooth2")._picture.polygons()["zmean"]) == 4 * 3751





def test_nmix3_five_translucent_levels() -> None:
    """The seed's Example 2 (five nested translucent contour3d levels, drawScene defaults)
    against misc3d's polygons. contour3d's vertices are float32 and a few cells split their
    quads along the other diagonal than misc3d's, so the matrix agrees to float32 precision and
    depths to the size of those moves; counts, alphas and lit colours agree exactly or to
    1/255 on average per level."""
    name = "nmix3_5levels_alpha"
    x = np.linspace(-2, 2, 40)
    th = np.linspace(0.05, 0.2, 5)
    al = np.linspace(0.1, 0.5, 5)
    s = misc3d.contour3d(nmix3, th, x, x, x, color=misc3d.heat_colors(5)[::-1], alpha=list(al),
                         engine="none")
    size = 200
    img = misc3d.draw_scene(s, width=size, height=size)
    ref = ref_polygons(name)
    assert img.transform is not None
    np.testing.assert_allclose(img.transform, ref_json()[name]["returned_matrix_t_rot"], atol=5e-8)
    ours = {k: np.asarray(v) for k, v in img._picture.polygons().items()}
    assert len(ours["zmean"]) == len(ref["zmean"]) == ref_json()[name]["n_polygons"]
    dz = np.abs(ours["zmean"] - ref["zmean"])  # both in painter's order (sorted)
    assert dz.max() < 6e-3 and dz.mean() < 1e-3
    for a in np.unique(ref["fill"][:, 3]):
        mine = ours["fill"][ours["fill"][:, 3] == a].astype(np.float64)
        theirs = ref["fill"][ref["fill"][:, 3] == a].astype(np.float64)
        assert len(mine) == len(theirs)
        np.testing.assert_allclose(mine.mean(axis=0), theirs.mean(axis=0), atol=0.1)
    # The picture covers what misc3d's polygons cover (silhouette within 2 %), and every
    # translucent layer shows through: the innermost (red) level tints the centre.
    from PIL import Image as PILImage
    from PIL import ImageDraw

    usr = ref_json()[name]["par_usr"]
    lo, hi = usr[0], usr[1]
    k = size / (hi - lo)
    mask = PILImage.new("L", (size, size), 0)
    dr = ImageDraw.Draw(mask)
    for xy in ref["xy"]:
        dr.polygon([((xy[2 * j] - lo) * k, (hi - xy[2 * j + 1]) * k) for j in range(3)], fill=255)
    cov_ref = (np.asarray(mask) > 0).sum()
    px = img.to_numpy()
    cov_ours = (px[..., 3] > 0).sum()
    assert abs(cov_ours - cov_ref) / cov_ref < 0.02
    flat = over_white(px)
    redness = flat[..., 0] - flat[..., 1]
    assert redness.max() > 100  # red over yellow: the inner levels are visible
