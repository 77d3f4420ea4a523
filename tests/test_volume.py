"""image3d and slices3d: selection and binning against numpy computations of misc3d's formulas,
pictures against independent numpy paintings and reference PNGs, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import misc3d
from fields import nmix3_volume
from imagecmp import assert_image_close  # the project's one picture-comparison helper
from misc3d import _engines, _volume
from misc3d._colors import to_rgba

IMAGES = Path(__file__).resolve().parent / "images"


@pytest.fixture(scope="module")
def nmix50():
    return nmix3_volume(50)


@pytest.fixture(scope="module")
def nmix40():
    return nmix3_volume(40)


def u8(rgba):
    return np.round(np.clip(rgba, 0, 1) * 255).astype(np.uint8)


# ---------------------------------------------------------------------------------------------
# image3d
# ---------------------------------------------------------------------------------------------


def expected_points(v, x, vlim, nc):
    """numpy: misc3d's selection and colour index, x fastest (R's which() order)."""
    bins = np.floor((nc - 1e-5) * (v - vlim[0]) / (vlim[1] - vlim[0]) + 1e-7)
    keep = (v >= vlim[0]) & (v <= vlim[1]) & (bins >= 0) & (bins < nc)
    i, j, k = np.nonzero(keep.transpose(2, 1, 0))[::-1]  # Fortran order: x fastest
    return np.stack([x[i], x[j], x[k]], axis=1), bins[i, j, k].astype(int)


def test_image3d_nmix3_default_vlim_counts_colours_alphas(nmix50):
    x, v = nmix50
    p = misc3d.image3d(v, x, x, x, engine="none")
    vlim = np.quantile(v, [0.9, 1.0])  # numpy's linear = R's type 7
    pos, bins = expected_points(v, x, vlim, 256)
    assert len(p) == len(pos) == int(((v >= vlim[0]) & (v <= vlim[1])).sum())
    np.testing.assert_array_equal(p.positions, pos)
    heat = to_rgba(misc3d.heat_colors(256))
    np.testing.assert_array_equal(p.colors, heat[bins])
    np.testing.assert_allclose(p.alphas, ((bins + 1) / 256) ** 2, rtol=1e-15)
    # the densest voxel is in the top bin with alpha 1, the threshold voxel in a low one
    assert p.alphas.max() == 1.0
    assert bins.min() == 0
    assert p.sprites and p.radius == pytest.approx(4 / 49)


def test_image3d_jitter_is_small_and_reproducible(nmix50):
    x, v = nmix50
    p0 = misc3d.image3d(v, x, x, x, engine="none")
    p1 = misc3d.image3d(v, x, x, x, jitter=True, engine="none")
    p2 = misc3d.image3d(v, x, x, x, jitter=True, engine="none")
    p3 = misc3d.image3d(v, x, x, x, jitter=5, engine="none")
    assert len(p1) == len(p0)
    np.testing.assert_array_equal(p1.positions, p2.positions)
    assert not np.array_equal(p1.positions, p3.positions)
    d = p1.positions - p0.positions
    step = x[1] - x[0]
    assert np.abs(d).max() <= step / 5 + 1e-12
    assert np.abs(d).max() > step / 10  # noise is really there
    assert abs(d.mean()) < step / 50  # and centred
    np.testing.assert_array_equal(p1.colors, p0.colors)


def test_image3d_vlim_breaks_alpha_and_grids():
    rng = np.random.default_rng(3)
    v = rng.uniform(0, 10, (7, 5, 6))
    v[0, 0, 0] = np.nan
    x = np.cumsum(rng.uniform(0.5, 2, 7))
    y = np.arange(5.0) * 0.25
    z = np.arange(6.0) * 3
    cols = ["red", "green", "blue"]
    p = misc3d.image3d(v, x, y, z, vlim=(2, 8), col=cols, alpha=[0.1, 0.5, 1.0], engine="none")
    bins = _volume.image3d_bins(v, (2, 8), 3)
    assert len(p) == int((bins >= 0).sum()) == int(((v >= 2) & (v <= 8)).sum())
    sel = np.nonzero((bins >= 0).transpose(2, 1, 0))[::-1]
    np.testing.assert_array_equal(p.alphas, np.array([0.1, 0.5, 1.0])[bins[sel]])
    np.testing.assert_array_equal(p.colors, to_rgba(cols)[bins[sel]])
    np.testing.assert_array_equal(p.positions[:, 0], x[sel[0]])
    assert p.radius == pytest.approx(0.25)
    # explicit breaks: (b0, b1], (b1, b2], (b2, b3] with the first closed (R's .bincode)
    br = [1.0, 2.0, 5.0, 9.5]
    q = misc3d.image3d(v, col=cols, breaks=br, sprites=False, radius=0.5, engine="none")
    qb = _volume.image3d_bins(v, (1, 9.5), 3, breaks=br)
    ref = np.digitize(v, br, right=True) - 1
    ref = np.where((v >= 1) & (v <= 9.5), np.maximum(ref, 0), -1)
    np.testing.assert_array_equal(qb, ref)
    assert len(q) == int((ref >= 0).sum())
    assert not q.sprites and q.radius == 0.5
    # alpha_power
    r = misc3d.image3d(v, vlim=(0, 10), col=cols, alpha_power=1, engine="none")
    assert set(np.round(r.alphas, 12)) == {round(1 / 3, 12), round(2 / 3, 12), 1.0}


def test_image3d_reads_any_dtype_and_memory_order(nmix50):
    x, v = nmix50
    ref = misc3d.image3d(v, engine="none")
    for w in (np.asfortranarray(v), v.T.copy().T, np.ascontiguousarray(v[::-1])[::-1]):
        p = misc3d.image3d(w, engine="none")
        np.testing.assert_array_equal(p.positions, ref.positions)
    vi = np.round(v * 1000).astype(np.int16)
    pi = misc3d.image3d(vi, engine="none")
    q = np.quantile(vi.astype(float), [0.9, 1.0])
    assert len(pi) == int(((vi >= q[0]) & (vi <= q[1])).sum())
    sub = v[::2, 1::3, :]  # a strided view, read in place
    ps = misc3d.image3d(sub, engine="none")
    pc = misc3d.image3d(np.ascontiguousarray(sub), engine="none")
    np.testing.assert_array_equal(ps.positions, pc.positions)
    np.testing.assert_array_equal(ps.alphas, pc.alphas)


def test_image3d_bad_input(nmix50):
    x, v = nmix50
    with pytest.raises(ValueError, match="v: expected a 3D"):
        misc3d.image3d(v[0], engine="none")
    with pytest.raises(ValueError, match="v: expected a 3D"):
        misc3d.image3d(v[..., None], engine="none")
    with pytest.raises(ValueError, match="breaks"):
        misc3d.image3d(v, col=["red", "blue"], breaks=[0, 1], engine="none")
    with pytest.raises(ValueError, match="breaks"):
        misc3d.image3d(v, col=["red", "blue"], breaks=[0, 1, 1], engine="none")
    with pytest.raises(ValueError, match="alpha"):
        misc3d.image3d(v, col=["red", "blue"], alpha=[0.5, 1.5], engine="none")
    with pytest.raises(ValueError, match="alpha"):
        misc3d.image3d(v, col=["red", "blue"], alpha=[0.5], engine="none")
    with pytest.raises(ValueError, match="x:"):
        misc3d.image3d(v, x[:10], engine="none")
    with pytest.raises(ValueError, match="y:"):
        misc3d.image3d(v, x, x[::-1], engine="none")
    with pytest.raises(ValueError, match="vlim"):
        misc3d.image3d(v, vlim=(1, 0), engine="none")
    with pytest.raises(TypeError, match="v:"):
        misc3d.image3d(v.astype(complex), engine="none")
    with pytest.raises(ValueError, match="engine"):
        misc3d.image3d(v, engine="nope")


# ---------------------------------------------------------------------------------------------
# slices3d: pictures against an independent numpy painting
# ---------------------------------------------------------------------------------------------

PLANE_AXES = {0: (1, 2), 1: (0, 2), 2: (0, 1)}


def plane_values(v, axis, idx):
    """(across, up) values of the plane through idx: numpy's own slicing."""
    sl = [slice(None)] * 3
    sl[axis] = idx[axis]
    return v[tuple(sl)]


def sample_plane(img, rect, shape2):
    """The picture's colour at every voxel centre of a plane: (n_across, n_up, 4)."""
    x, y, w, h = rect
    na, nb = shape2
    c = np.arange(na)
    u = np.arange(nb)
    px = np.floor(x + (c + 0.5) * w / na).astype(int)
    py = np.floor(y + (nb - u - 0.5) * h / nb).astype(int)
    return img[py[None, :], px[:, None]]


def numpy_colors(vals, cols, lim, bg):
    """misc3d/image() colour of each value, bg where unpainted (outside lim or NaN)."""
    nc = len(cols)
    with np.errstate(invalid="ignore"):
        zi = np.floor((nc - 1e-5) * (vals - lim[0]) / (lim[1] - lim[0]) + 1e-7)
    ok = (zi >= 0) & (zi < nc)
    out = np.empty(vals.shape + (4,))
    out[:] = bg
    out[ok] = cols[zi[ok].astype(int)]
    return out, ok


def over(top, a, bottom):
    at = top[..., 3:] * a
    ab = bottom[..., 3:]
    ao = at + ab * (1 - at)
    rgb = (top[..., :3] * at + bottom[..., :3] * ab * (1 - at)) / np.where(ao > 0, ao, 1)
    return np.concatenate([rgb, ao], axis=-1)


def test_slices3d_nmix3_heat_matches_numpy(nmix40):
    x, v = nmix40
    idx = (12, 25, 30)
    img = misc3d.slices3d(v, col1=misc3d.heat_colors(256), engine="standard", index=idx,
                          cross=False, width=480).to_numpy()
    lay = _volume.plane_layout(v.shape, width=480, main="Three Planes View")
    assert img.shape == (lay["height"], 480, 4)
    heat = to_rgba(misc3d.heat_colors(256))
    lim = (v.min(), v.max())
    assert [a for a, _ in lay["planes"]] == [1, 0, 2]  # counterclockwise: x-z, y-z / x-y
    for axis, rect in lay["planes"]:
        vals = plane_values(v, axis, idx)
        exp, ok = numpy_colors(vals, heat, lim, [1, 1, 1, 1])
        assert ok.all()
        got = sample_plane(img, rect, vals.shape)
        np.testing.assert_array_equal(got, u8(exp))


def test_slices3d_overlay_rlim2_matches_numpy():
    n = (30, 36, 20)
    g = np.meshgrid(*(np.linspace(-1, 1, k) for k in n), indexing="ij")
    anat = np.where(g[0] ** 2 + g[1] ** 2 / 1.2 + g[2] ** 2 < 0.8, 100 + 50 * g[2], 0.0)
    anat[anat == 0] = np.nan  # outside the head: NaN, drawn transparent
    blob = 4 * np.exp(-((g[0] - 0.2) ** 2 + g[1] ** 2 + (g[2] - 0.1) ** 2) / 0.05)
    idx = (18, 18, 11)
    col2 = misc3d.heat_colors(20)
    img = misc3d.slices3d(anat, blob, rlim2=(2, np.inf), col2=col2, alpha=0.6, engine="standard",
                          index=idx, cross=False, main="Regions above threshold values.",
                          width=500, bg="black").to_numpy()
    lay = _volume.plane_layout(n, width=500, main="x")
    gray = to_rgba(misc3d.gray_colors(512))
    c2 = to_rgba(col2)
    lim1 = (np.nanmin(anat), np.nanmax(anat))
    lim2 = (2.0, blob.max())
    black = np.array([0, 0, 0, 1.0])
    saw_overlay = saw_nan = 0
    for axis, rect in lay["planes"]:
        a = plane_values(anat, axis, idx)
        b = plane_values(blob, axis, idx)
        base, ok1 = numpy_colors(a, gray, lim1, [0, 0, 0, 0])
        top, ok2 = numpy_colors(b, c2, lim2, [0, 0, 0, 0])
        exp = np.where(ok2[..., None], over(top, 0.6, base), base)
        exp = over(exp, 1.0, np.broadcast_to(black, exp.shape))
        got = sample_plane(img, rect, a.shape).astype(int)
        assert np.abs(got - u8(exp).astype(int)).max() <= 1
        saw_overlay += int((ok2 & ok1).sum())
        saw_nan += int(np.isnan(a).sum())
    assert saw_overlay > 20 and saw_nan > 100


def test_slices3d_rlim1_leaves_voxels_unpainted_and_cross():
    v = np.arange(4 * 5 * 6, dtype=np.float32).reshape(4, 5, 6)
    img = misc3d.slices3d(v, rlim1=(30, 90), engine="standard", index=(1, 2, 3),
                          width=300, main="").to_numpy()
    lay = _volume.plane_layout(v.shape, width=300)
    gray = to_rgba(misc3d.gray_colors(512))
    seen_in = seen_out = 0
    for axis, rect in lay["planes"]:
        vals = plane_values(v, axis, (1, 2, 3))
        exp, ok = numpy_colors(vals.astype(float), gray, (30, 90), [1, 1, 1, 1])
        got = sample_plane(img, rect, vals.shape)
        a, b = PLANE_AXES[axis]
        keep = np.ones(vals.shape, bool)  # skip the crosshair rows/columns
        keep[(1, 2, 3)[a], :] = False
        keep[:, (1, 2, 3)[b]] = False
        np.testing.assert_array_equal(got[keep], u8(exp)[keep])
        seen_out += int((~ok & keep).sum())
        seen_in += int((ok & keep).sum())
        # the crosshair (green) passes through the current voxel's centre
        assert tuple(got[(1, 2, 3)[a], (1, 2, 3)[b]]) == (0, 255, 0, 255)
    assert seen_in > 10 and seen_out > 10


def test_slices3d_spacing_keeps_proportions():
    v = np.zeros((64, 64, 16))
    v[20:40, 20:40, 4:12] = 1
    lay = _volume.plane_layout(v.shape, spacing=(1, 1, 4), width=600, main="Three Planes View")
    rects = {a: r for a, r in lay["planes"]}
    for axis, (_x0, _y0, w, h) in rects.items():
        a, b = PLANE_AXES[axis]
        phys = (v.shape[a] * (1, 1, 4)[a], v.shape[b] * (1, 1, 4)[b])
        assert w / h == pytest.approx(phys[0] / phys[1], rel=0.03)
    flat = _volume.plane_layout(v.shape, width=600)
    assert flat["planes"][0][1][3] < rects[1][3] / 3  # unscaled z is squashed 4x
    img = misc3d.slices3d(v, spacing=(1, 1, 4), engine="standard", width=600).to_numpy()
    assert img.shape[:2] == (lay["height"], 600)
    grids = (np.arange(64.0), np.arange(64.0), np.arange(16.0) * 4)
    img2 = misc3d.slices3d(v, spacing=grids, engine="standard", width=600).to_numpy()
    np.testing.assert_array_equal(img, img2)


def test_slices3d_layouts_4d_and_aliases(nmix40):
    x, v = nmix40
    lay = _volume.plane_layout(v.shape, layout="clockwise", width=400)
    assert [a for a, _ in lay["planes"]] == [0, 1, 2]
    cw = misc3d.slices3d(v, layout="cl", engine="standard", width=400).to_numpy()
    ccw = misc3d.slices3d(v, engine="standard", width=400).to_numpy()
    assert cw.shape == ccw.shape and not np.array_equal(cw, ccw)
    # the seed's keywords
    seed = misc3d.slices3d(vol=v, col=misc3d.heat_colors(256), engine="standard", width=400)
    new = misc3d.slices3d(v, col1=misc3d.heat_colors(256), engine="standard", width=400)
    np.testing.assert_array_equal(seed.to_numpy(), new.to_numpy())
    # 4D: the 4th index picks the time point; a 3D overlay applies to every time point
    v4 = np.stack([v, 2 * v, v[::-1]], axis=3)
    lim = (0.0, 2 * v.max())
    pics = [misc3d.slices3d(v4, rlim1=lim, engine="standard", index=(5, 6, 7, t), width=400,
                            cross=False).to_numpy() for t in range(3)]
    lay = _volume.plane_layout(v.shape, width=400, main="x")
    gray = to_rgba(misc3d.gray_colors(512))
    for t in range(3):
        for axis, rect in lay["planes"]:
            vals = plane_values(v4[..., t], axis, (5, 6, 7))
            exp, _ = numpy_colors(vals, gray, lim, [1, 1, 1, 1])
            np.testing.assert_array_equal(sample_plane(pics[t], rect, vals.shape), u8(exp))
    over4 = misc3d.slices3d(v4, v, rlim2=(0.1, np.inf), engine="standard", width=400)
    assert over4.to_numpy().shape == pics[0].shape


def test_slices3d_bad_input(nmix40):
    x, v = nmix40
    with pytest.raises(ValueError, match="vol2"):
        misc3d.slices3d(v, v[:-1], engine="standard")
    with pytest.raises(ValueError, match="vol2"):
        misc3d.slices3d(v, np.stack([v, v], axis=3), engine="standard")
    with pytest.raises(ValueError, match="vol1: expected a 3D or 4D"):
        misc3d.slices3d(v[0], engine="standard")
    with pytest.raises(ValueError, match="vol1: expected a 3D or 4D"):
        misc3d.slices3d(v[..., None, None], engine="standard")
    with pytest.raises(ValueError, match="vol2: expected a 3D or 4D"):
        misc3d.slices3d(v, v[0], engine="standard")
    with pytest.raises(ValueError, match="alpha"):
        misc3d.slices3d(v, v, alpha=1.5, engine="standard")
    with pytest.raises(ValueError, match="alpha"):
        misc3d.slices3d(v, alpha=-0.1, engine="standard")
    with pytest.raises(ValueError, match="layout"):
        misc3d.slices3d(v, layout="c", engine="standard")
    with pytest.raises(ValueError, match="rlim1"):
        misc3d.slices3d(v, rlim1=(1, 0), engine="standard")
    with pytest.raises(ValueError, match="spacing"):
        misc3d.slices3d(v, spacing=(1, 0, 1), engine="standard")
    with pytest.raises(ValueError, match="index"):
        misc3d.slices3d(v, index=(40, 0, 0), engine="standard")
    with pytest.raises(TypeError):
        misc3d.slices3d(v, v, (0, 1))  # only vol2 may be positional


# ---------------------------------------------------------------------------------------------
# reference pictures
# ---------------------------------------------------------------------------------------------


def test_slices3d_reference_pictures(nmix40):
    x, v = nmix40
    img = misc3d.slices3d(v, main="View of a mixture of three tri-variate normals",
                          col1=misc3d.heat_colors(256), engine="standard", width=320)
    assert_image_close(img.to_numpy(), IMAGES / "volume_slices3d_nmix3_heat.png", tol=2,
                       max_frac=0.002)
    blob = np.where(v > 0.1, v * 30, 0.0)
    img2 = misc3d.slices3d(v, blob, rlim2=(2, np.inf), col2=misc3d.heat_colors(20),
                           main="Regions above threshold values.", engine="standard", width=320,
                           index=(25, 16, 25))
    assert_image_close(img2.to_numpy(), IMAGES / "volume_slices3d_overlay_rlim2.png", tol=2,
                       max_frac=0.002)


@pytest.mark.parametrize("jitter", [False, True])
def test_image3d_reference_pictures(nmix50, jitter):
    x, v = nmix50
    img = misc3d.image3d(v, x, x, x, jitter=jitter, engine="standard", width=200, height=200)
    name = f"volume_image3d_nmix3{'_jitter' if jitter else ''}.png"
    assert_image_close(img.to_numpy(), IMAGES / name, tol=3, max_frac=0.01)


def test_slices3d_view_without_a_window_falls_back_to_the_standard_picture(nmix40, monkeypatch):
    x, v = nmix40
    monkeypatch.setattr(_engines, "_WARNED", False)
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "MISC3D_VIEW"):
        monkeypatch.delenv(k, raising=False)
    with pytest.warns(RuntimeWarning, match="no display; slices3d's planes are drawn by the software"):
        img = misc3d.slices3d(v, width=300)  # engine="view" by default
    ref = misc3d.slices3d(v, width=300, engine="standard")
    assert isinstance(img, misc3d.Image)
    np.testing.assert_array_equal(img.to_numpy(), ref.to_numpy())


@pytest.mark.parametrize("order", ["C", "F", "transposed", "strided", "4d"])
def test_slice_extraction_matches_numpy_in_any_memory_order(order):
    from misc3d import _misc3d

    rng = np.random.default_rng(7)
    base = rng.standard_normal((9, 7, 5, 3)).astype(np.float32)
    v = {
        "C": base[..., 0].copy(),
        "F": np.asfortranarray(base[..., 1]),
        "transposed": base[..., 2].copy().transpose(1, 2, 0).copy().transpose(2, 0, 1),
        "strided": base[::1, ::-1, ::2, 0],
        "4d": np.asfortranarray(base),
    }[order]
    t = 2 if v.ndim == 4 else 0
    vt = v[..., t] if v.ndim == 4 else v
    for axis in range(3):
        for i in (0, vt.shape[axis] - 1):
            got = _misc3d.volume_slice(v, axis, i, t)
            # rows top to bottom = the up axis decreasing; columns = the across axis
            np.testing.assert_array_equal(got, np.take(vt, i, axis=axis).T[::-1].astype(float))
