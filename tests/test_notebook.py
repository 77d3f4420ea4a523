"""Issue 29: a notebook walks the README's tour with the software renderer, converts to trimesh
and PyVista and back, and uses a matplotlib colour map; it is executed with nbclient and every
output cell is checked."""

from __future__ import annotations

import base64
import io
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

NOTEBOOK = Path(__file__).parent / "notebooks" / "tour.ipynb"


def _png(output: dict) -> np.ndarray:  # type: ignore[type-arg]
    from PIL import Image

    data = base64.b64decode(output["data"]["image/png"])
    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGBA"))


def _text(outputs: list) -> str:  # type: ignore[type-arg]
    return "".join(o.get("text", "") for o in outputs if o["output_type"] == "stream" and o.get("name") == "stdout")


def _images(outputs: list) -> list[np.ndarray]:  # type: ignore[type-arg]
    return [_png(o) for o in outputs if "data" in o and "image/png" in o["data"]]


def test_tour_notebook(tmp_path: Path) -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(shutil.copy(NOTEBOOK, tmp_path / "tour.ipynb"), as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) == 10
    for c in code:
        assert not [o for o in c.outputs if o["output_type"] == "error"], c.source
    out = [c.outputs for c in code]

    assert _text(out[0]).split() == ["3308", "50.03", "-33.2"]
    (ball,) = _images(out[1])  # the Image shows as PNG
    assert ball.shape == (800, 800, 4) and (ball[..., 3] > 0).mean() > 0.2
    assert (tmp_path / "ball.png").stat().st_size > 1000
    (orange,) = _images(out[2])
    lit = orange[orange[..., 3] == 255]
    assert orange.shape == (300, 300, 4) and np.median(lit[:, 0]) > 150 and np.median(lit[:, 2]) < 60
    assert re.fullmatch(r"\S*teapot\.glb True True\n", _text(out[3])), _text(out[3])
    assert _text(out[4]).split() == ["Trimesh", "33.23", "True", "True", "33.23"]
    assert _text(out[5]).split() == ["PolyData", "3308", "33.23", "True"]
    import matplotlib

    plasma = matplotlib.colormaps["plasma"]([0.0, 0.5, 1.0]).round(3).tolist()
    lines = _text(out[6]).strip()
    assert lines == str(plasma), lines
    (levels,) = _images(out[6])
    assert levels.shape == (300, 300, 4)
    (fig,) = _images(out[7])  # plt.imshow(img): the inline backend's figure
    assert fig.shape[0] > 100 and _text(out[7]).strip() == "(800, 800, 4)"
    assert _text(out[8]).split() == ["10320", "(40,", "40,", "40)"]
    (slices,) = _images(out[9])
    assert slices.shape[1] == 320
