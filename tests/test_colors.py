"""Colour names, hex strings, tuples and R's palettes."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import misc3d
from conftest import REFERENCE
from misc3d._colors import to_rgba

PALETTES = json.loads((REFERENCE / "r-values" / "palettes.json").read_text())
FUNCS = {
    "heat.colors": misc3d.heat_colors,
    "terrain.colors": misc3d.terrain_colors,
    "topo.colors": misc3d.topo_colors,
    "rainbow": misc3d.rainbow,
    "gray.colors": misc3d.gray_colors,
    "cm.colors": misc3d.cm_colors,
}


@pytest.mark.parametrize("key", sorted(PALETTES))
def test_palettes_match_r_exactly(key: str) -> None:
    name, n = key[:-1].split("(")
    assert FUNCS[name](int(n)) == PALETTES[key]


def test_all_r_colour_names() -> None:
    rows = list(csv.DictReader((REFERENCE / "r-values" / "r_colors.csv").open()))
    assert len(rows) == 657
    names = [r["name"] for r in rows]
    got = to_rgba(names)
    want = np.array([[int(r["r"]), int(r["g"]), int(r["b"])] for r in rows]) / 255.0
    np.testing.assert_array_equal(got[:, :3], want)
    assert (got[:, 3] == 1).all()
    assert set(names) <= set(misc3d.color_names())


def test_r_meaning_wins_and_css_extras() -> None:
    np.testing.assert_array_equal(to_rgba("green"), [[0, 1, 0, 1]])
    np.testing.assert_allclose(to_rgba("teal"), [[0, 128 / 255, 128 / 255, 1]])
    np.testing.assert_array_equal(to_rgba("Light Gray"), to_rgba("lightgray"))


def test_hex_tuples_arrays() -> None:
    np.testing.assert_allclose(to_rgba("#FF000080"), [[1, 0, 0, 128 / 255]])
    np.testing.assert_allclose(to_rgba("#0f0"), [[0, 1, 0, 1]])
    np.testing.assert_allclose(to_rgba((0.5, 0.25, 1.0)), [[0.5, 0.25, 1.0, 1.0]])
    np.testing.assert_allclose(to_rgba([(0, 0, 0, 0.5), "white"]), [[0, 0, 0, 0.5], [1, 1, 1, 1]])
    np.testing.assert_allclose(to_rgba(np.zeros((3, 3))), np.c_[np.zeros((3, 3)), np.ones(3)])
    assert to_rgba("transparent")[0, 3] == 0


def test_palette_alpha() -> None:
    assert misc3d.heat_colors(2, alpha=0.5) == ["#FF000080", "#FFFF0080"]


def test_unknown_colour_is_named() -> None:
    with pytest.raises(ValueError, match=r'color: unknown colour "chartreux"'):
        to_rgba("chartreux")
    with pytest.raises(ValueError, match="color2"):
        misc3d.make_triangles(np.eye(3), np.eye(3), np.eye(3)[::-1], color2="nocolour")
    with pytest.raises(ValueError, match="invalid hex"):
        to_rgba("#12345")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        to_rgba((2.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="alpha"):
        misc3d.rainbow(3, alpha=2)
    with pytest.raises(ValueError, match="n:"):
        misc3d.heat_colors(-1)


def test_matplotlib_colormap_names() -> None:
    from misc3d._colors import palette_colors

    cm = palette_colors("viridis")
    assert cm.shape == (256, 4)
    np.testing.assert_allclose(palette_colors("red"), [[1, 0, 0, 1]])
