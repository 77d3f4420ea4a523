"""Shared test fixtures and the reference material the tests carry (``tests/reference/``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

#: misc3d's own outputs, copied into the repository (provenance in ``reference/README.md``).
REFERENCE = Path(__file__).resolve().parent / "reference"


def soup_rows(name: str) -> np.ndarray:
    """misc3d's triangle soup ``reference/meshes/NAME.gz``: one row ``x1,y1,z1,...,z3`` each.

    ``name`` is the file's name without the ``.gz`` (``"a_ball_len20.csv"``) or with it.
    """
    path = REFERENCE / "meshes" / (name if name.endswith(".gz") else name + ".gz")
    return np.loadtxt(path, delimiter=",", skiprows=1)


def soup_mesh(name: str, **kw: object):  # type: ignore[no-untyped-def]
    """misc3d's soup welded into an indexed ``Triangles3D`` (identical corners merged)."""
    import misc3d

    verts, inv = np.unique(soup_rows(name).reshape(-1, 3), axis=0, return_inverse=True)
    return misc3d.Triangles3D(verts, inv.reshape(-1, 3).astype(np.int32), **kw)


@pytest.fixture(scope="session")
def reference() -> Path:
    """``tests/reference``."""
    return REFERENCE
