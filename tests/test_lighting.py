"""phong_lighting and persp_lighting against misc3d's own outputs (reference/render/
render_reference.json: 7 normals x 4 lights x 4 materials), and their argument checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

import misc3d
from conftest import REFERENCE

LIGHTING = json.loads((REFERENCE / "render" / "render_reference.json").read_text())["lighting"]


def _hex(s: str) -> np.ndarray:
    s = s.lstrip("#")
    return np.array([int(s[i : i + 2], 16) for i in range(0, 8, 2)])


CASES = sorted(LIGHTING["values"])


def test_reference_covers_everything() -> None:
    assert len(CASES) >= 32
    assert {c.split("|")[0] for c in CASES} == {"phong", "persp"}


@pytest.mark.parametrize("case", CASES)
def test_matches_misc3d(case: str) -> None:
    kind, light, mat, *extra = case.split("|")
    light_v = [float(x) for x in light.split("=")[1].split(",")]
    material = mat.split("=")[1]
    color, color2, alpha = LIGHTING["color"], LIGHTING["color2"], 1.0
    if extra:  # "color=green3,color2=NA->color,alpha=0.5"
        opts = dict(kv.split("=") for kv in extra[0].split(","))
        color, color2, alpha = opts["color"], None, float(opts["alpha"])
    fn = misc3d.phong_lighting if kind == "phong" else misc3d.persp_lighting
    out = fn(
        np.array(LIGHTING["normals"]), LIGHTING["view"], light_v, color, color2, alpha, material
    )
    assert out.shape == (7, 4)
    assert out.min() >= 0 and out.max() <= 1
    values = LIGHTING["values"][case]
    if isinstance(values, str):
        # misc3d fails ("color intensity ... not in [0,1]") where the intensity exceeds 1;
        # we clamp instead.
        assert "not in [0,1]" in values
        assert out.max() == 1.0
        return
    want = np.array([_hex(s) for s in values])
    got = np.floor(out * 255 + 0.5)
    assert np.abs(got - want).max() <= 1, f"{case}: got {got}, want {want}"


def test_aliases_and_custom_material() -> None:
    assert misc3d.phongLighting is misc3d.phong_lighting
    n = np.array([[0.0, 0.0, 1.0]])
    # ambient + diffuse = 1 with no specular: the colour itself.
    out = misc3d.phong_lighting(
        n, (0, 0, 1), (0, 0, 1), "blue", None, 0.5,
        {"ambient": 0.2, "diffuse": 0.8, "specular": 0.0},
    )
    np.testing.assert_allclose(out, [[0, 0, 1, 0.5]])
    # Intensity scales persp lighting.
    half = misc3d.persp_lighting(n, (0, 0, 1), (0, 0, 1, 0.5), "white")
    np.testing.assert_allclose(half[0, :3], 0.5)


def test_back_faces_take_color2_and_flip() -> None:
    n = np.array([[0.0, 0.0, -1.0]])
    out = misc3d.phong_lighting(n, (0, 0, 1), (0, 0, 1), "red", "blue", 1.0, "dull")
    np.testing.assert_allclose(out, [[0, 0, 1, 1]])


@pytest.mark.parametrize(
    ("kwargs", "exc", "word"),
    [
        ({"material": "wood"}, ValueError, "material"),
        ({"light": (1, 2)}, ValueError, "light"),
        ({"light": (0, 0, 0)}, ValueError, "light"),
        ({"normals": np.zeros((2, 2))}, ValueError, "normals"),
        ({"view": (0, 0)}, ValueError, "view"),
        ({"color": ["red", "blue", "green"]}, ValueError, "color"),
        ({"alpha": 2.0}, ValueError, "alpha"),
    ],
)
def test_bad_input(kwargs: dict, exc: type, word: str) -> None:
    args = {
        "normals": np.array([[0.0, 0, 1], [1, 0, 0]]),
        "view": (0, 0, 1),
        "light": (0, 0, 1),
        "color": "red",
        "color2": None,
        "alpha": 1.0,
        "material": "default",
    }
    args.update(kwargs)
    with pytest.raises(exc, match=word):
        misc3d.phong_lighting(**args)
