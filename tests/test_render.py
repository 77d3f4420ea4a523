"""draw_scene and Image: picture quality against analytic expectations (silhouettes, seams,
intersections, transparency, splats), add, SVG/PNG output, custom lighting, bad input, and
reference-PNG snapshots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import misc3d
from imagecmp import assert_image_close, image_diff, read_png
from misc3d import _render, datasets

IMAGES = Path(__file__).resolve().parent / "images"


def uv_sphere(r: float = 1.0, n: int = 96, center=(0.0, 0.0, 0.0), **props) -> misc3d.Triangles3D:
    """A closed UV sphere with outward-facing triangles."""
    th = np.linspace(0, np.pi, n // 2 + 1)
    ph = np.linspace(0, 2 * np.pi, n + 1)[:-1]
    T, P = np.meshgrid(th[1:-1], ph, indexing="ij")
    v = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    v = np.vstack([[0, 0, 1], v, [0, 0, -1]]) * r + np.asarray(center)
    rings, m = len(th) - 2, n
    idx = lambda i, j: 1 + i * m + (j % m)  # noqa: E731
    f = []
    for j in range(m):
        f.append([0, idx(0, j), idx(0, j + 1)])
        f.append([len(v) - 1, idx(rings - 1, j + 1), idx(rings - 1, j)])
    for i in range(rings - 1):
        for j in range(m):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            f += [[a, b, c], [a, c, d]]
    t = misc3d.Triangles3D(v, np.array(f), **props)
    # misc3d's orientation (b - a) x (c - b): make the normals point outward.
    if t.signed_volume() < 0:
        t = misc3d.Triangles3D(v, np.array(f)[:, ::-1], **props)
    return t


def plane(z_of_x, color: str, n: int = 1) -> misc3d.Triangles3D:
    x = np.linspace(-1, 1, n + 1)
    return misc3d.surface_triangles(x, x, lambda x, y: z_of_x(x) + 0 * y, color=color)


def frame_scale(img: misc3d.Image) -> float:
    """Pixels per plot unit of a standard-engine picture (the 8 corners of [-1, 1]^3 through
    the view, expanded by 4 %)."""
    corners = np.array([[x, y, z, 1] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    p = corners @ img.transform
    p = p[:, :3] / p[:, 3:]
    lo, hi = p.min(), p.max()
    return min(img.width, img.height) / ((hi - lo) * 1.08)


# -- Image -------------------------------------------------------------------------------------


def test_image_class(tmp_path: Path) -> None:
    px = np.zeros((5, 7, 4), np.uint8)
    px[..., 0] = 200
    px[..., 3] = 255
    img = misc3d.Image(px, np.eye(4))
    assert img.to_numpy().shape == (5, 7, 4) and img.width == 7 and img.height == 5
    np.testing.assert_array_equal(img.transform, np.eye(4))
    assert img._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    p = img.save(tmp_path / "a.png")
    np.testing.assert_array_equal(read_png(p), px)
    assert misc3d.Image(px).transform is None
    with pytest.raises(ValueError, match="rgba"):
        misc3d.Image(np.zeros((5, 7, 3), np.uint8))
    with pytest.raises(TypeError, match="rgba"):
        misc3d.Image(np.zeros((5, 7, 4), np.float64))
    with pytest.raises(ValueError, match="transform"):
        misc3d.Image(px, np.eye(3))
    with pytest.raises(ValueError, match="path"):
        img.save(tmp_path / "a.jpg")


def test_meshes_display_inline() -> None:
    png = datasets.teapot()._repr_png_()
    assert png is not None and png[:4] == b"\x89PNG"
    assert read_png_bytes(png).shape == (400, 400, 4)


def read_png_bytes(b: bytes) -> np.ndarray:
    return np.asarray(misc3d._misc3d.png_decode(b))


# -- quality -----------------------------------------------------------------------------------


def test_sphere_silhouette_is_a_disc() -> None:
    """The unit sphere in [-1, 1]^3 projects to a disc of radius 1 (plot units) with
    anti-aliased edges: total coverage = pi r^2 pixels."""
    img = misc3d.draw_scene(uv_sphere(n=128), width=200, height=200)
    a = img.to_numpy()[..., 3] / 255.0
    r = frame_scale(img)
    polygon_area = 0.5 * 128 * np.sin(2 * np.pi / 128)  # the 128-gon inscribed in the disc
    assert a.sum() == pytest.approx(polygon_area * r * r, rel=0.01)
    # Anti-aliased: partly covered pixels on the rim.
    assert ((a > 0.05) & (a < 0.95)).sum() > 2 * np.pi * r * 0.5
    # The centre pixel sits at the picture's centre.
    ys, xs = np.nonzero(a > 0.5)
    assert abs(xs.mean() - 99.5) < 0.5 and abs(ys.mean() - 99.5) < 0.5


def test_no_seams_between_adjacent_triangles() -> None:
    """A flat grid of 800 triangles seen face on: every pixel inside is exactly one colour."""
    x = np.linspace(-1, 1, 21)
    t = misc3d.surface_triangles(x, x, np.zeros((21, 21)), color="red", material="dull")
    img = misc3d.draw_scene(t, screen=[], width=128, height=128).to_numpy()
    s = 128 / 2.16
    lo, hi = int(64 - s) + 2, int(64 + s) - 2
    inner = img[lo:hi, lo:hi].reshape(-1, 4)
    assert len(np.unique(inner, axis=0)) == 1
    np.testing.assert_array_equal(inner[0], [255, 0, 0, 255])


def test_intersecting_surfaces_occlude_correctly() -> None:
    """Planes z = x (red) and z = -x (blue) cross at x = 0; seen from +z, red is in front for
    x > 0 and blue for x < 0 (each plane is 2 triangles of mean depth 0: misc3d's painter
    gets one half wrong)."""
    red = plane(lambda x: x, "red")
    blue = plane(lambda x: -x, "blue")
    for scene in ([red, blue], [blue, red]):
        img = misc3d.draw_scene(scene, screen=[], lighting=flat, width=100, height=100)
        px = img.to_numpy()
        right = px[30:70, 60:80].reshape(-1, 4)
        left = px[30:70, 20:40].reshape(-1, 4)
        assert (right[:, 0] == 255).all() and (right[:, 2] == 0).all()
        assert (left[:, 2] == 255).all() and (left[:, 0] == 0).all()


def flat(normals, view, light, color, color2, alpha, material):  # noqa: ANN001, ANN201
    """A lighting function that returns the colour itself."""
    out = np.array(color, dtype=float)
    out[:, 3] *= alpha
    return out


def test_translucency_is_order_independent_and_composites() -> None:
    """Nested translucent spheres: the same picture whatever the scene order, and the centre
    is the back-to-front composite of the four layers it sees."""
    outer = uv_sphere(1.0, color="red", alpha=0.3)
    inner = uv_sphere(0.5, color="blue", alpha=0.5)
    kw = dict(screen=[], lighting=flat, width=96, height=96, xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1))
    a = misc3d.draw_scene([outer, inner], **kw).to_numpy()
    b = misc3d.draw_scene([inner, outer], **kw).to_numpy()
    np.testing.assert_array_equal(a, b)
    # Centre: outer back, inner back, inner front, outer front (premultiplied "over").
    c = np.zeros(4)
    for rgb, al in [((1, 0, 0), 0.3), ((0, 0, 1), 0.5), ((0, 0, 1), 0.5), ((1, 0, 0), 0.3)]:
        c = np.array([*(np.array(rgb) * al), al]) + c * (1 - al)
    want = np.array([*(c[:3] / c[3]), c[3]]) * 255
    np.testing.assert_allclose(a[48, 48].astype(float), want, atol=1.5)


def test_wire_frames_are_antialiased_lines() -> None:
    img = misc3d.draw_scene(datasets.teapot(), fill=False, width=128, height=128).to_numpy()
    a = img[..., 3]
    assert (img[a > 0][:, :3] == 0).all()  # black lines
    assert ((a > 0) & (a < 255)).sum() > 500  # partial coverage: anti-aliased
    assert (a == 255).sum() > 200


def test_points_are_round_splats_depth_sorted() -> None:
    """A sprite of radius 0.25 (data units) covers pi (0.25 s)^2 pixels; behind an opaque
    plane it is hidden, in front of it it shows."""
    pts = misc3d.Points3D([[0, 0, 0]], [[0, 0, 1, 1]], radius=0.25)
    box = dict(xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1), screen=[], width=160, height=160)
    img = misc3d.draw_scene(pts, **box)
    r = 0.25 * frame_scale(img)
    assert (img.to_numpy()[..., 3] / 255).sum() == pytest.approx(np.pi * r * r, rel=0.02)
    wall = plane(lambda x: 0 * x + 0.5, "red")
    hidden = misc3d.draw_scene([pts, wall], lighting=flat, **box).to_numpy()
    assert (hidden[80, 80] == [255, 0, 0, 255]).all()
    front = misc3d.Points3D([[0, 0, 0.9]], [[0, 0, 1, 1]], radius=0.25)
    shown = misc3d.draw_scene([front, wall], lighting=flat, **box).to_numpy()
    assert (shown[80, 80] == [0, 0, 255, 255]).all()
    # sprites=False: small fixed dots, whatever the radius.
    dots = misc3d.Points3D([[0, 0, 0], [0.5, 0.5, 0]], [[0, 0, 0, 1]], radius=5.0, sprites=False)
    d = misc3d.draw_scene(dots, **box).to_numpy()[..., 3] / 255
    assert 2 * 2 < d.sum() < 2 * 12


def test_translucent_points_blend() -> None:
    pts = misc3d.Points3D([[0, 0, 0], [0, 0, 0.5]], [[1, 0, 0, 1], [0, 0, 1, 1]], alphas=0.5, radius=0.2)
    box = dict(xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1), screen=[], width=64, height=64)
    p = misc3d.draw_scene(pts, **box).to_numpy()[32, 32].astype(float)
    # blue (near) over red: alpha 0.75, rgb = (0.25 red + 0.5 blue) / 0.75.
    np.testing.assert_allclose(p, [255 / 3, 0, 255 * 2 / 3, 0.75 * 255], atol=1.5)


def test_float32_vertices_render_like_float64() -> None:
    t = datasets.teapot()
    t32 = misc3d.Triangles3D(t.vertices.astype(np.float32), t.faces, color="red")
    a = misc3d.draw_scene(t, width=96, height=96).to_numpy()
    b = misc3d.draw_scene(t32, width=96, height=96).to_numpy()
    assert image_diff(a, b, 8).mean() < 0.002


def test_depth_cueing_and_background() -> None:
    t = datasets.teapot()
    plain = misc3d.draw_scene(t, width=96, height=96, col_bg="navy").to_numpy()
    assert (plain[0, 0] == [0, 0, 128, 255]).all()
    cued = misc3d.draw_scene(t, width=96, height=96, col_bg="navy", depth=0.8).to_numpy()
    fg = plain[..., 0] > 100  # teapot pixels (red)
    assert cued[fg][:, 2].mean() > plain[fg][:, 2].mean() + 5  # blended towards navy


def test_grid_engine_frames_smaller() -> None:
    t = uv_sphere()
    a = misc3d.draw_scene(t, width=100, height=100).to_numpy()[..., 3].sum()
    b = misc3d.draw_scene(t, engine="grid", width=100, height=100).to_numpy()[..., 3].sum()
    assert b / a == pytest.approx((0.8 * 1.08) ** 2, rel=0.02)


def test_non_square_keeps_aspect() -> None:
    img = misc3d.draw_scene(uv_sphere(), width=160, height=80).to_numpy()[..., 3] > 127
    ys, xs = np.nonzero(img)
    assert (xs.max() - xs.min()) == pytest.approx(ys.max() - ys.min(), abs=2)


def test_mesh_without_faces_draws_nothing() -> None:
    # Its vertices are not referenced: they take no part in the frame (misc3d ranges over the
    # triangles' corners), and the other meshes draw as without it.
    empty = misc3d.Triangles3D(np.full((3, 3), 9.0), np.zeros((0, 3), dtype=np.int64))
    t = datasets.teapot()
    alone = misc3d.draw_scene(empty, width=64, height=64)
    assert not alone.to_numpy().any()
    with_it = misc3d.draw_scene([t, empty], width=64, height=64)
    without = misc3d.draw_scene(t, width=64, height=64)
    np.testing.assert_array_equal(with_it.to_numpy(), without.to_numpy())
    np.testing.assert_array_equal(with_it.transform, without.transform)


# -- add, files --------------------------------------------------------------------------------


def test_add_draws_over_the_current_picture() -> None:
    t = datasets.teapot()
    first = misc3d.draw_scene(t, width=96, height=96)
    assert _render.current_image() is first
    pts = misc3d.Points3D([[0, 0, 0]], [[0, 0, 1, 1]], radius=0.3)
    both = misc3d.draw_scene(pts, add=True)
    assert both.to_numpy().shape == (96, 96, 4)
    np.testing.assert_allclose(both.transform, first.transform)
    n_blue = (both.to_numpy()[..., 2] > 200).sum()
    assert n_blue > 20
    # The teapot is still there.
    assert ((both.to_numpy()[..., 0] > 200) & (both.to_numpy()[..., 2] < 50)).sum() > 500
    # add=image draws over that one.
    again = misc3d.draw_scene(pts, add=first)
    np.testing.assert_array_equal(again.to_numpy(), both.to_numpy())
    # Over a plain Image (no scene): composited over its pixels.
    px = np.zeros((96, 96, 4), np.uint8)
    px[..., 1] = 255
    px[..., 3] = 255
    over = misc3d.draw_scene(t, add=misc3d.Image(px)).to_numpy()
    assert (over[0, 0] == [0, 255, 0, 255]).all()


def test_add_without_picture_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_render, "_current", None)
    with pytest.raises(ValueError, match="add"):
        misc3d.draw_scene(datasets.teapot(), add=True)


def test_png_file(tmp_path: Path) -> None:
    img = misc3d.draw_scene(datasets.teapot(), width=64, height=64, file=tmp_path / "t.png")
    np.testing.assert_array_equal(read_png(tmp_path / "t.png"), img.to_numpy())


def test_svg_file_matches_png(tmp_path: Path) -> None:
    cairosvg = pytest.importorskip("cairosvg")
    t = datasets.teapot("red", "green")
    img = misc3d.draw_scene(t, width=160, height=160, file=tmp_path / "t.svg")
    text = (tmp_path / "t.svg").read_text()
    assert text.startswith("<svg") and text.count("<path") == 3751
    png = cairosvg.svg2png(bytestring=text.encode(), output_width=160, output_height=160)
    raster = read_png_bytes(png)
    assert image_diff(raster, img.to_numpy(), 48).mean() < 0.03


def test_translucent_mesh_wire_lines_png_and_svg(tmp_path: Path) -> None:
    """col_mesh on a translucent mesh: the wire lines are drawn (opaque, in the PNG) and every
    translucent triangle is stroked in col_mesh in the SVG (without col_mesh, translucent
    triangles are not stroked in their fill colour, which would show as a darker mesh)."""
    cairosvg = pytest.importorskip("cairosvg")
    x = np.linspace(-1, 1, 5)
    t = misc3d.surface_triangles(x, x, lambda x, y: 0 * x, color="red", alpha=0.5,
                                 col_mesh="blue")
    img = misc3d.draw_scene(t, width=120, height=120, screen={"x": 0}, file=tmp_path / "w.svg")
    px = img.to_numpy()
    blue = (px[..., 2] > 200) & (px[..., 0] < 60) & (px[..., 3] > 200)
    red = (px[..., 0] > 200) & (px[..., 2] < 60) & (np.abs(px[..., 3].astype(int) - 128) <= 2)
    assert blue.sum() > 300 and red.sum() > 2000
    text = (tmp_path / "w.svg").read_text()
    paths = [ln for ln in text.splitlines() if ln.startswith("<path")]
    assert len(paths) == len(t) and all('stroke="#0000ff"' in ln for ln in paths)
    assert all('fill-opacity="0.5020"' in ln for ln in paths)
    png = cairosvg.svg2png(bytestring=text.encode(), output_width=120, output_height=120)
    raster = read_png_bytes(png)
    rblue = (raster[..., 2] > 200) & (raster[..., 0] < 60) & (raster[..., 3] > 200)
    assert abs(int(rblue.sum()) - int(blue.sum())) < 0.5 * blue.sum()
    plain = misc3d.draw_scene(t.update(col_mesh=None), width=120, height=120, screen={"x": 0},
                              file=tmp_path / "p.svg")
    assert "stroke=" not in (tmp_path / "p.svg").read_text().split("<g", 1)[1].split(">", 1)[1]
    assert (plain.to_numpy()[..., 2] < 60).all()


@pytest.mark.parametrize("engine", ["standard", "grid"])
def test_polynum_changes_nothing(engine: str) -> None:
    """misc3d's polynum only batches grid.polygon calls: the picture is the same for any value."""
    t = datasets.teapot("red", "green")
    a = misc3d.draw_scene(t, width=64, height=64, engine=engine).to_numpy()
    for n in (1, 7, 100000):
        b = misc3d.draw_scene(t, width=64, height=64, engine=engine, polynum=n).to_numpy()
        np.testing.assert_array_equal(a, b)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="polynum"):
            misc3d.draw_scene(t, width=16, height=16, polynum=bad)


# -- custom lighting ---------------------------------------------------------------------------


def test_custom_lighting_callable() -> None:
    seen = {}

    def constant(normals, view, light, color, color2, alpha, material):  # noqa: ANN001, ANN202
        seen.update(n=normals.shape, view=tuple(view), light=tuple(light), mat=material.name)
        out = np.zeros((len(normals), 4))
        out[:] = [0.2, 0.4, 0.6, 1.0]
        return out

    img = misc3d.draw_scene(datasets.teapot(), lighting=constant, light=(1, 0, 0), width=64, height=64)
    px = img.to_numpy()
    assert (px[px[..., 3] == 255][:, :3] == [51, 102, 153]).all()
    assert seen == {"n": (3751, 3), "view": (0, 0, 1), "light": (1, 0, 0), "mat": "default"}


# -- bad input ---------------------------------------------------------------------------------


def bad_shape(normals, *args):  # noqa: ANN001, ANN002, ANN201
    return np.zeros((len(normals), 3))


@pytest.mark.parametrize(
    ("kwargs", "exc", "word"),
    [
        ({"light": (0, 1)}, ValueError, "light"),
        ({"light": (0, 0, 1, 1, 1)}, ValueError, "light"),
        ({"distance": 1.5}, ValueError, "distance"),
        ({"distance": -0.1}, ValueError, "distance"),
        ({"screen": {"w": 30}}, ValueError, "screen"),
        ({"screen": [("x", 30, 2)]}, ValueError, "screen"),
        ({"screen": 5}, TypeError, "screen"),
        ({"lighting": bad_shape}, ValueError, "lighting"),
        ({"lighting": lambda *a: "red"}, TypeError, "lighting"),
        ({"lighting": "phong"}, TypeError, "lighting"),
        ({"width": 0}, ValueError, "width"),
        ({"height": 100000}, ValueError, "height"),
        ({"width": 12.5}, TypeError, "width"),
        ({"file": "picture.jpg"}, ValueError, "file"),
        ({"depth": 2}, ValueError, "depth"),
        ({"aspect": (1, -1)}, ValueError, "aspect"),
        ({"r_mat": np.eye(3)}, ValueError, "r_mat"),
        ({"xlim": (1, 0)}, ValueError, "xlim"),
        ({"col_bg": "nocolour"}, ValueError, "col_bg"),
        ({"engine": "opengl"}, ValueError, "engine"),
        ({"add": "yes"}, TypeError, "add"),
    ],
)
def test_bad_input(kwargs: dict, exc: type, word: str) -> None:
    with pytest.raises(exc, match=word):
        misc3d.draw_scene(datasets.teapot(), width=kwargs.pop("width", 32), **kwargs)


def test_unknown_material_is_an_error() -> None:
    with pytest.raises(ValueError, match="material"):
        datasets.teapot().update(material="wood")


def test_bad_scene() -> None:
    with pytest.raises(TypeError, match="scene"):
        misc3d.draw_scene([datasets.teapot(), "teapot"])


# -- snapshots (guard against change; the parity tests check against misc3d) -------------------


def nested_balls() -> list[misc3d.Triangles3D]:
    cols = ["yellow", "orange", "red"]
    return [uv_sphere(r, n=48, color=c, alpha=a) for r, c, a in zip((1.0, 0.7, 0.4), cols, (0.2, 0.35, 0.5))]


SNAPSHOTS = {
    "teapot_default": lambda: (datasets.teapot("red", "green"), {"screen": [("y", -30), ("x", 40)], "scale": False}),
    "teapot_smooth2_metal": lambda: (
        datasets.teapot("red", "green").update(material="metal", smooth=2),
        {"screen": [("y", -30), ("x", 40)], "scale": False},
    ),
    "teapot_wire": lambda: (datasets.teapot(), {"fill": False}),
    "nested_translucent": lambda: (nested_balls(), {}),
    "perspective_depth_grid": lambda: (
        datasets.teapot("steelblue"),
        {"perspective": True, "depth": 0.6, "engine": "grid", "col_bg": "white"},
    ),
    "points_and_mesh": lambda: (
        [
            uv_sphere(0.6, n=32, color="gray80"),
            misc3d.Points3D(
                np.random.default_rng(1).uniform(-1, 1, (200, 3)),
                np.tile([[0.1, 0.3, 0.9, 1.0]], (200, 1)),
                alphas=0.7,
                radius=0.05,
            ),
        ],
        {},
    ),
}


@pytest.mark.parametrize("name", sorted(SNAPSHOTS))
def test_snapshot(name: str) -> None:
    scene, kw = SNAPSHOTS[name]()
    img = misc3d.draw_scene(scene, width=128, height=128, **kw)
    assert_image_close(img.to_numpy(), IMAGES / f"render_{name}.png", tol=24, max_frac=0.005)


def test_parametric3d_standard_engine_returns_image() -> None:
    """parametric3d(engine="standard") goes through draw_scene: a unit sphere gives a disc."""
    img = misc3d.parametric3d(
        lambda u, v: np.cos(u) * np.sin(v),
        lambda u, v: np.sin(u) * np.sin(v),
        lambda u, v: np.cos(v),
        umin=0, umax=2 * np.pi, vmin=0, vmax=np.pi, n=60,
        engine="standard", width=120, height=120,
    )
    assert isinstance(img, misc3d.Image)
    r = frame_scale(img)
    assert (img.to_numpy()[..., 3] / 255).sum() == pytest.approx(np.pi * r * r, rel=0.02)


def test_filled_mesh_with_col_mesh_draws_borders() -> None:
    """A filled mesh with col_mesh: the fill plus its edges as lines in col_mesh (drawn over
    the fill, hidden behind nearer surfaces)."""
    x = np.linspace(-1, 1, 5)
    t = misc3d.surface_triangles(x, x, np.zeros((5, 5)), color="red", col_mesh="black")
    px = misc3d.draw_scene(t, screen=[], lighting=flat, width=120, height=120).to_numpy()
    inside = px[10:110, 10:110].reshape(-1, 4)
    dark = (inside[:, 0] < 100).sum()
    red = ((inside[:, 0] == 255) & (inside[:, 1] == 0)).sum()
    assert dark > 500 and red > 5000
    # The middle grid line x = 0 is a dark column through the picture.
    assert (px[20:100, 59:61, 0] < 150).all(axis=0).any()
