"""kde3d: misc3d's estimator against R's values for the quakes data, and against a direct
evaluation of the formula."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import misc3d
from misc3d import kde3d
from misc3d._kde import bandwidth_nrd


@pytest.fixture(scope="module")
def ref(reference: Path) -> dict:
    return json.loads((reference / "r-values" / "kde3d_quakes.json").read_text())


@pytest.fixture(scope="module")
def quakes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = misc3d.datasets.quakes()
    return q["long"], q["lat"], -q["depth"]


def test_quakes_matches_r(ref, quakes):
    gx, gy, gz, d = kde3d(*quakes, n=40)
    assert d.shape == (40, 40, 40) and d.dtype == np.float64
    np.testing.assert_allclose(gx, ref["x"], rtol=1e-14)
    np.testing.assert_allclose(gy, ref["y"], rtol=1e-14)
    np.testing.assert_allclose(gz, ref["z"], rtol=1e-14)
    assert d.sum() == pytest.approx(ref["d_sum"], rel=1e-12)
    assert d.max() == pytest.approx(ref["d_max"], rel=1e-12)
    for e in ref["d_at"]:
        assert d[tuple(e["i"])] == pytest.approx(e["d"], rel=1e-10), e


def test_default_bandwidths_match_r(ref, quakes):
    h = [bandwidth_nrd(a) / 6 for a in quakes]
    np.testing.assert_allclose(h, ref["h"], rtol=1e-13)
    # Passing R's bandwidths explicitly gives the same estimate.
    _, _, _, d1 = kde3d(*quakes, n=40)
    _, _, _, d2 = kde3d(*quakes, h=ref["h"], n=40)
    np.testing.assert_allclose(d1, d2, rtol=1e-13, atol=0)


def _direct(x, y, z, h, gx, gy, gz):
    def phi(g, data, s):
        return np.exp(-0.5 * ((g[:, None] - data[None, :]) / s) ** 2) / (s * np.sqrt(2 * np.pi))

    ax, ay, az = phi(gx, x, h[0]), phi(gy, y, h[1]), phi(gz, z, h[2])
    return np.einsum("il,jl,kl->ijk", ax, ay, az) / len(x)


def test_matches_the_formula_with_recycled_arguments():
    rng = np.random.default_rng(7)
    x, y, z = rng.normal(size=(3, 57))
    gx, gy, gz, d = kde3d(x, y, z, h=[0.3, 0.5], n=[5, 7], lims=[-2, 2])
    # h and n recycled R-style: (0.3, 0.5, 0.3), (5, 7, 5); lims (-2, 2) on every axis.
    assert d.shape == (5, 7, 5)
    np.testing.assert_allclose(gx, np.linspace(-2, 2, 5), atol=1e-15)
    np.testing.assert_allclose(gy, np.linspace(-2, 2, 7), atol=1e-15)
    want = _direct(x, y, z, [0.3, 0.5, 0.3], gx, gy, gz)
    np.testing.assert_allclose(d, want, rtol=1e-12, atol=1e-300)


def test_six_limits_and_scalar_h():
    rng = np.random.default_rng(1)
    x, y, z = rng.uniform(size=(3, 30))
    gx, gy, gz, d = kde3d(x, y, z, h=0.2, n=4, lims=[0, 1, -1, 1, 2, 3])
    assert (gx[0], gx[-1], gy[0], gy[-1], gz[0], gz[-1]) == (0, 1, -1, 1, 2, 3)
    np.testing.assert_allclose(d, _direct(x, y, z, [0.2] * 3, gx, gy, gz), rtol=1e-12)


def test_density_integrates_to_about_one():
    rng = np.random.default_rng(3)
    x, y, z = rng.normal(size=(3, 200))
    gx, gy, gz, d = kde3d(x, y, z, n=30, lims=[-6, 6])
    cell = np.diff(gx)[0] * np.diff(gy)[0] * np.diff(gz)[0]
    assert d.sum() * cell == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize(
    "kwargs, exc, arg",
    [
        ({"y": np.zeros(4)}, ValueError, "y"),
        ({"z": np.zeros(6)}, ValueError, "z"),
        ({"x": np.array([0, 1, np.nan, 3, 4.0])}, ValueError, "x"),
        ({"z": np.array([0, 1, np.inf, 3, 4.0])}, ValueError, "z"),
        ({"n": 1}, ValueError, "n"),
        ({"n": [10, 1, 10]}, ValueError, "n"),
        ({"n": 2.5}, ValueError, "n"),
        ({"n": "20"}, TypeError, "n"),
        ({"h": 0}, ValueError, "h"),
        ({"h": [0.1, -1, 0.1]}, ValueError, "h"),
        ({"h": [0.1, 0.1, 0.1, 0.1]}, ValueError, "h"),
        ({"lims": [0, 1, 2]}, ValueError, "lims"),
        ({"lims": [0, np.nan]}, ValueError, "lims"),
        ({"x": np.zeros((5, 1))}, ValueError, "x"),
    ],
)
def test_bad_input_names_the_argument(kwargs, exc, arg):
    args = {"x": np.arange(5.0), "y": np.arange(5.0) ** 2, "z": np.sin(np.arange(5.0))}
    args.update(kwargs)
    with pytest.raises(exc, match=rf"^{arg}:"):
        kde3d(**args)


def test_data_without_spread_needs_h():
    with pytest.raises(ValueError, match=r"^z:.*pass h"):
        kde3d(np.arange(5.0), np.arange(5.0), np.ones(5))
    # With h it works: the density is then a product of normals around z = 1.
    _, _, gz, d = kde3d(
        np.arange(5.0), np.arange(5.0), np.ones(5), h=1, n=3, lims=[0, 4, 0, 4, 0, 2]
    )
    assert d[:, :, 1].sum() > d[:, :, 0].sum()
