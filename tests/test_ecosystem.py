"""Issue 29: strict arguments, masked and labelled arrays, colour maps, array-like pictures,
meshes in and out of trimesh, PyVista and meshio, orientation, and the headless viewer recipe.

Every test here failed on main before the change it covers (see the commit messages)."""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import misc3d
from misc3d import view as mview

X = np.linspace(-2, 2, 20)


def sphere(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    return x**2 + y**2 + z**2


def ball(**kw: object) -> misc3d.Triangles3D:
    out = misc3d.contour3d(sphere, 4, X, X, X, engine="none", **kw)  # type: ignore[arg-type]
    assert isinstance(out, misc3d.Triangles3D)
    return out


@pytest.fixture
def no_display(monkeypatch: pytest.MonkeyPatch) -> None:
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "MISC3D_VIEW"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setattr(misc3d._engines, "_WARNED", False)


# -- unknown keywords -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, func, hint",
    [
        (lambda: misc3d.contour3d(sphere, 4, X, X, X, colour="red", engine="none"), "contour3d", "color"),
        (lambda: misc3d.contour3d(sphere, 4, X, X, X, draw=False, colour="red"), "contour3d", "color"),
        (lambda: misc3d.contour3d(sphere, 4, X, X, X, engine="none", **{"col.mesh": "red"}), "contour3d", "col_mesh"),
        (lambda: misc3d.contour3d(sphere, 4, X, X, X, engine="view", lightning=None), "contour3d", "lighting"),
        (lambda: misc3d.image3d(np.ones((3, 3, 3)), engine="none", colour="red"), "image3d", "col"),
        (lambda: misc3d.parametric3d(np.cos, np.sin, np.cos, umin=0, umax=1, vmin=0, vmax=1, engine="none", colr="red"), "parametric3d", "color"),
        (lambda: misc3d.draw_scene(ball(), lightning=None), "draw_scene", "lighting"),
        (lambda: misc3d.draw_scene(ball(), engine="view", lightning=None), "draw_scene", "lighting"),
        (lambda: misc3d.drawScene(ball(), scren={"z": 1}), "draw_scene", "screen"),
        (lambda: misc3d.export_scene(ball(), "x.off", fmt="off"), "export_scene", "format"),
        (lambda: misc3d.slices3d(np.ones((3, 3, 3)), colour="red"), "slices3d", "col"),
        (lambda: misc3d.kde3d([1, 2, 3], [1, 2, 4], [3, 2, 1], nn=5), "kde3d", "n"),
        (lambda: misc3d.update_triangles(ball(), colour="red"), "update_triangles", "color"),
        (lambda: misc3d.make_triangles(np.eye(3), alhpa=1), "make_triangles", "alpha"),
        (lambda: misc3d.points_tetrahedra(1, 2, 3, colour="red"), "points_tetrahedra", "color"),
        (lambda: misc3d.draw_scene_view(ball(), colour="red"), "draw_scene_view", None),
    ],
)
def test_unknown_keywords_name_the_function_and_the_nearest_name(call, func, hint) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(TypeError) as e:
        call()
    msg = str(e.value)
    assert msg.startswith(f"{func}() got an unexpected keyword argument"), msg
    if hint is not None:
        assert msg.endswith(f"did you mean {hint!r}?"), msg


def test_view_only_arguments_with_the_standard_engine() -> None:
    with pytest.raises(TypeError, match=r"contour3d\(\): 'bbox' is only for engine='view'"):
        misc3d.contour3d(sphere, 4, X, X, X, engine="standard", bbox=True)
    # and the view engine takes it (engine="none" accepts what a later draw would)
    assert isinstance(misc3d.contour3d(sphere, 4, X, X, X, engine="none", bbox=True), misc3d.Triangles3D)


# -- levels, masked arrays --------------------------------------------------------------------


@pytest.mark.parametrize("level", ["4", ["1", "2"], b"4", np.array(["4"]), [1.0, None], True])
def test_levels_must_be_numbers(level: object) -> None:
    with pytest.raises(TypeError, match="level: expected a number or a sequence of numbers"):
        misc3d.contour3d(sphere, level, X, X, X, engine="none")  # type: ignore[arg-type]


def test_masked_volumes_honour_their_mask() -> None:
    g = np.linspace(-2, 2, 30)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    v = x**2 + y**2 + z**2
    keep = x > 0
    ma = np.ma.masked_array(v, mask=~keep)
    with_mask = misc3d.contour3d(v, 2, engine="none", mask=keep)
    masked = misc3d.contour3d(ma, 2, engine="none")
    assert isinstance(with_mask, misc3d.Triangles3D) and isinstance(masked, misc3d.Triangles3D)
    assert len(masked) == len(with_mask) == 1910  # the whole ball has 3980
    np.testing.assert_array_equal(masked.faces, with_mask.faces)
    np.testing.assert_array_equal(masked.vertices, with_mask.vertices)
    # the array's mask combines with mask=
    both = misc3d.contour3d(ma, 2, engine="none", mask=y > 0)
    ref = misc3d.contour3d(v, 2, engine="none", mask=keep & (y > 0))
    assert isinstance(both, misc3d.Triangles3D) and isinstance(ref, misc3d.Triangles3D)
    assert len(both) == len(ref) == 916
    # masked values are never read: garbage under the mask changes nothing
    junk = np.ma.masked_array(np.where(keep, v, np.nan), mask=~keep)
    assert len(misc3d.contour3d(junk, 2, engine="none")) == 1910  # type: ignore[arg-type]
    # compute_contour3d too
    tri = misc3d.compute_contour3d(ma, level=2)
    assert tri.shape == (3 * 1910, 3)


# -- warnings point at the user's line; the viewer recipe works headless ----------------------


def test_fallback_warning_points_at_the_callers_line(no_display: None) -> None:
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        viewer = misc3d.contour3d(sphere, 4, X, X, X, width=64, height=64)
    ws = [w for w in rec if "no display" in str(w.message)]
    assert len(ws) == 1 and ws[0].filename == __file__, [(w.filename, w.lineno) for w in rec]
    viewer.close()
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        misc3d.parametric3d(
            lambda u, v: u, lambda u, v: v, lambda u, v: np.where(u > 0.5, np.nan, u * v),
            umin=0, umax=1, vmin=0, vmax=1, n=5, engine="none",
        )  # fmt: skip
    ws = [w for w in rec if "dropped" in str(w.message)]
    assert len(ws) == 1 and ws[0].filename == __file__


def test_readme_viewer_recipe_works_headless(no_display: None, tmp_path: Path) -> None:
    with pytest.warns(RuntimeWarning, match="no display"):
        viewer = misc3d.contour3d(sphere, 4, X, X, X, width=120, height=100)
    assert isinstance(viewer, misc3d.Viewer) and isinstance(viewer, misc3d.SoftwareViewer)
    assert viewer.is_open()
    before = np.asarray(viewer).copy()
    assert before.shape == (100, 120, 4)
    mesh = misc3d.translate_triangles(ball(color="red"), 1.5, 0, 0)
    assert viewer.add(mesh) is viewer
    after = np.asarray(viewer)
    red = (after[..., 0] > 150) & (after[..., 1] < 80) & (after[..., 3] > 0)
    assert red.sum() > 100 and not np.array_equal(before, after)
    shot = viewer.screenshot(tmp_path / "shot.png", 80, 60)
    from PIL import Image as PILImage

    with PILImage.open(shot) as im:
        assert im.size == (80, 60)
        px = np.asarray(im.convert("RGBA"))
    assert ((px[..., 0] > 150) & (px[..., 1] < 80) & (px[..., 3] > 0)).sum() > 30
    assert viewer._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    viewer.close()
    assert not viewer.is_open()
    with pytest.raises(mview.ViewerError, match="closed"):
        viewer.add(mesh)
    # add=True draws into the last software viewer, as it does into the last window
    v2 = misc3d.contour3d(sphere, 4, X, X, X, width=50, height=50)
    assert misc3d.draw_scene(mesh, engine="view", add=True) is v2
    v2.close()


# -- colour maps --------------------------------------------------------------------------------


def test_colormaps_wherever_colour_functions_are_accepted() -> None:
    matplotlib = pytest.importorskip("matplotlib")
    viridis = matplotlib.colormaps["viridis"]
    g = np.linspace(-2, 2, 24)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    v = x**2 + y**2 + z**2
    # several levels: one colour per level, by value (as matplotlib's contour)
    ms = misc3d.contour3d(v, [1, 2, 3], engine="none", color="viridis")
    assert isinstance(ms, list)
    np.testing.assert_allclose(np.vstack([m.color for m in ms]), viridis([0.0, 0.5, 1.0]))
    # one level (and any mesh): by the z of the triangle midpoints, over the mesh's range
    import matplotlib.cm

    for spec in ("viridis", viridis, matplotlib.cm.viridis):
        m = misc3d.contour3d(v, 2, engine="none", color=spec)
        assert isinstance(m, misc3d.Triangles3D)
        zm = m.midpoints()[:, 2]
        np.testing.assert_allclose(m.color, viridis((zm - zm.min()) / (zm.max() - zm.min())))
    t = misc3d.make_triangles(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 1.0], [0, 0, 2.0]]).T,
                              np.array([[0, 1, 2], [0, 1, 3]]).T, color="plasma")  # fmt: skip
    np.testing.assert_allclose(t.color, matplotlib.colormaps["plasma"]([0.0, 1.0]))
    # R's palettes as colour maps, and colour names still win over colormap names
    h = misc3d.contour3d(v, [1, 3], engine="none", color=misc3d.heat_colors)
    assert isinstance(h, list)
    np.testing.assert_allclose(h[0].color, misc3d._colors.to_rgba("#FF0000"))
    grey = misc3d.contour3d(v, 2, engine="none", color="gray")
    assert isinstance(grey, misc3d.Triangles3D) and grey.color.shape == (1, 4)
    with pytest.raises(ValueError, match="color"):
        misc3d.contour3d(v, 2, engine="none", color="no_such_map")


# -- Image is array-like -----------------------------------------------------------------------


def test_image_is_array_like() -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = misc3d.draw_scene(ball(), width=90, height=70)
    a = np.asarray(img)
    assert a is img.to_numpy() and a.shape == (70, 90, 4) and img.shape == (70, 90, 4)
    assert np.asarray(img, dtype=np.float64).dtype == np.float64
    c = np.array(img)
    assert c is not a and np.array_equal(c, a)
    fig, ax = plt.subplots()
    shown = ax.imshow(img)
    np.testing.assert_array_equal(np.asarray(shown.get_array()), a)
    plt.close(fig)
    assert img._repr_png_()[:4] == b"\x89PNG"


# -- xarray ------------------------------------------------------------------------------------


def test_xarray_coordinates_become_the_grids() -> None:
    xr = pytest.importorskip("xarray")
    g = np.linspace(-2, 2, 21)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    v = x**2 + (y - 0.5) ** 2 + z**2
    xs, ys, zs = 3 * g, g + 10, -g  # z decreasing (as latitudes often are)
    da = xr.DataArray(v, dims=("lon", "lat", "depth"), coords={"lon": xs, "lat": ys, "depth": zs})
    m = misc3d.contour3d(da, 2, engine="none")
    ref = misc3d.contour3d(v[:, :, ::-1], 2, xs, ys, zs[::-1], engine="none")
    assert isinstance(m, misc3d.Triangles3D) and isinstance(ref, misc3d.Triangles3D)
    np.testing.assert_array_equal(m.vertices, ref.vertices)
    np.testing.assert_array_equal(m.faces, ref.faces)
    lo, hi = m.bounds()
    assert lo[1] > 9 and hi[0] > 3  # not index space
    # given grids win
    idx = misc3d.contour3d(da, 2, x=np.arange(21.0), engine="none")
    assert isinstance(idx, misc3d.Triangles3D) and idx.bounds()[1][0] < 21
    # image3d: points at the coordinates
    p = misc3d.image3d(da, engine="none", vlim=(0, 100))
    assert isinstance(p, misc3d.Points3D)
    np.testing.assert_allclose(p.positions.min(axis=0), [xs.min(), ys.min(), zs.min()])
    np.testing.assert_allclose(p.positions.max(axis=0), [xs.max(), ys.max(), zs.max()])
    # slices3d: the coordinates set the voxel size (x three times as long as y)
    a = misc3d.slices3d(da, engine="standard")
    b = misc3d.slices3d(v, engine="standard", spacing=(0.6, 0.2, 0.2))
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


# -- meshes in and out -------------------------------------------------------------------------


def test_ball_keeps_misc3d_winding_and_exports_outward() -> None:
    b = ball()
    assert b.signed_volume() == pytest.approx(-33.2315, abs=1e-3)  # R's misc3d: -33.2
    out = b.oriented("outward")
    assert out.signed_volume() == pytest.approx(33.2315, abs=1e-3)
    assert b.oriented("inward") is b and b.oriented("keep") is b
    with pytest.raises(ValueError, match="orientation: expected one of"):
        b.oriented("up")


def test_trimesh_round_trip() -> None:
    trimesh = pytest.importorskip("trimesh")
    b = ball(color="orange")
    tm = b.to_trimesh()
    assert isinstance(tm, trimesh.Trimesh)
    assert tm.is_watertight and tm.volume == pytest.approx(33.2315, abs=1e-3)
    np.testing.assert_array_equal(tm.visual.face_colors[0], [255, 165, 0, 255])
    back = misc3d.Triangles3D.from_trimesh(tm)
    np.testing.assert_allclose(back.vertices, b.vertices)
    np.testing.assert_array_equal(back.faces, b.faces[:, [0, 2, 1]])
    np.testing.assert_allclose(back.color, [[1.0, 165 / 255, 0.0, 1.0]])
    same = misc3d.Triangles3D.from_trimesh(b.to_trimesh(orientation="keep"), material="shiny")
    np.testing.assert_array_equal(same.faces, b.faces)
    assert same.material.name == "shiny"


def test_pyvista_and_meshio_round_trips() -> None:
    pv = pytest.importorskip("pyvista")
    meshio = pytest.importorskip("meshio")
    tea = misc3d.datasets.teapot()
    heat = misc3d.update_triangles(tea, color2=misc3d.heat_colors(len(tea)))
    pd = heat.to_pyvista()
    assert isinstance(pd, pv.PolyData) and pd.n_cells == len(tea)
    assert pd.active_scalars_name == "RGBA"
    want = np.asarray(misc3d._colors.to_rgba(misc3d.heat_colors(len(tea))))  # the outside
    got = misc3d.Triangles3D.from_pyvista(pd)
    np.testing.assert_allclose(got.color, want, atol=0.5 / 255)
    assert got.signed_volume() > 0 > tea.signed_volume()
    mm = heat.to_meshio()
    assert isinstance(mm, meshio.Mesh)
    got2 = misc3d.Triangles3D.from_meshio(mm)
    np.testing.assert_allclose(got2.color, want)
    np.testing.assert_array_equal(got2.faces, got.faces)


def _stl_triangles(path: str) -> tuple[np.ndarray, np.ndarray]:
    data = Path(path).read_bytes()
    (n,) = struct.unpack("<I", data[80:84])
    rec = np.frombuffer(data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")], count=n, offset=84)
    return rec["n"].astype(np.float64), rec["v"].astype(np.float64)


def test_stl_is_outward_by_default_and_facet_normals_follow_the_winding(tmp_path: Path) -> None:
    b = ball()
    for orientation, sign in ((None, 1), ("outward", 1), ("keep", -1)):
        p = misc3d.export_scene(b, tmp_path / f"b{orientation}.stl", orientation=orientation)
        n, v = _stl_triangles(p)
        cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 1])
        cross /= np.linalg.norm(cross, axis=1, keepdims=True)
        assert np.all(np.einsum("ij,ij->i", n, cross) > 0.999)
        vol = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6
        assert vol == pytest.approx(sign * 33.2315, abs=1e-3)
        r = misc3d.read_mesh(p)
        assert isinstance(r, misc3d.Triangles3D)
        assert r.signed_volume() == pytest.approx(sign * 33.2315, abs=1e-3)
    # OFF keeps misc3d's (R's) winding by default
    r = misc3d.read_mesh(misc3d.export_scene(b, tmp_path / "b.off"))
    assert isinstance(r, misc3d.Triangles3D)
    assert r.signed_volume() == pytest.approx(-33.2315, abs=1e-3)


def test_glb_and_ply_keep_the_colours_the_picture_shows(tmp_path: Path) -> None:
    # the README's shiny teapot: heat colours on the side the picture shows (color2)
    tea = misc3d.datasets.teapot()
    shiny = misc3d.update_triangles(tea, material="metal", color2=misc3d.heat_colors(len(tea)), smooth=2)
    want = np.asarray(misc3d._colors.to_rgba(misc3d.heat_colors(len(tea))))
    img = np.asarray(misc3d.draw_scene(shiny, width=200, height=200))
    lit = img[img[..., 3] > 0]
    assert (lit[:, 1] > 100).mean() > 0.1  # the picture is not plain red
    for ext in ("glb", "ply", "obj", "off"):
        r = misc3d.read_mesh(misc3d.export_scene(shiny, tmp_path / f"tea.{ext}"))
        assert isinstance(r, misc3d.Triangles3D), ext
        if ext == "off":  # misc3d's format keeps misc3d's winding: the front colour
            np.testing.assert_allclose(r.color, [[1.0, 0.0, 0.0, 1.0]])
            continue
        assert len(r.color) == len(tea), ext
        # glTF stores linear colours (converted back on reading): within a 16-bit step
        np.testing.assert_allclose(r.color, want, atol=1.01 / 255, err_msg=ext)


def test_off_with_face_colours_loads_in_meshio_pyvista_and_read_mesh(tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    pv = pytest.importorskip("pyvista")
    b = ball()
    cols = np.random.default_rng(1).uniform(0, 1, (len(b), 4))
    painted = misc3d.update_triangles(b, color=cols)
    p = misc3d.export_scene([painted, misc3d.translate_triangles(b, 5, 0, 0)], tmp_path / "p.off")
    m = meshio.read(p)
    assert len(m.points) == 2 * len(b.vertices) and m.cells_dict["triangle"].shape == (2 * len(b), 3)
    grid = pv.read(p)
    assert grid.n_cells == 2 * len(b)
    r = misc3d.read_mesh(p)
    assert isinstance(r, misc3d.Triangles3D) and len(r) == 2 * len(b)
    np.testing.assert_allclose(r.color[: len(b)], cols, atol=1e-6)
    np.testing.assert_allclose(r.color[len(b) :], [[1, 1, 1, 1]] * len(b))


def test_read_mesh_refuses_what_it_cannot_read(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="programs for other tools"):
        misc3d.read_mesh(misc3d.export_scene(ball(), tmp_path / "b.asy"))
    with pytest.raises(ValueError, match="unsupported file type '.xyz'"):
        misc3d.read_mesh(tmp_path / "b.xyz")
    with pytest.raises(FileNotFoundError):
        misc3d.read_mesh(tmp_path / "missing.ply")
    (tmp_path / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n")
    with pytest.raises(ValueError, match="truncated"):
        misc3d.read_mesh(tmp_path / "bad.off")
