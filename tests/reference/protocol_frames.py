"""Writes ``protocol/*.bin``: request frames of the viewer's pipe protocol made by Python's
encoder (``misc3d.view._encode_scene`` and ``_encode_slices``, the one encoder; the Rust side,
``crates/misc3d-view/src/protocol.rs``, only decodes). The viewer's tests decode them and fuzz
their bytes; ``tests/test_protocol_frames.py`` checks that the files are what this script
writes now.

Run from the repository root after changing the encoder: ``python tests/reference/protocol_frames.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from misc3d import Points3D, Triangles3D
from misc3d.view import _encode_scene, _encode_slices

OUT = Path(__file__).resolve().parent / "protocol"

_BG = (1.0, 1.0, 1.0, 1.0)
_LIGHT = (0.0, 0.0, 1.0, 1.0)
_SCREEN = [("z", 40.0), ("x", -60.0)]


def _scene() -> list[object]:
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    tri = Triangles3D(v, [[0, 1, 2]], color="red", color2="blue", col_mesh="black", smooth=2,
                      material="metal")  # fmt: skip
    pts = Points3D([[0.5, 0.5, 0.5]], [[0.0, 1.0, 0.0, 1.0]], alphas=[0.5], radius=0.1)
    return [tri, pts]


def frames() -> dict[str, bytes]:
    """The frames, by file name."""
    scene = _scene()
    out = {
        # a mesh (normals, two colours, a wire colour, a material) and a point set, added,
        # with perspective and depth cueing
        "scene.bin": _encode_scene(scene, True, _BG, _LIGHT, False, _SCREEN, True, 0.2, 0.25),
        # hostile: a perspective distance past 1 (the Python side refuses it before encoding)
        "scene_far.bin": _encode_scene(scene, False, _BG, _LIGHT, False, [], True, 1.5),
    }
    bad = scene[0]
    assert isinstance(bad, Triangles3D)
    bad = bad.update()
    bad._faces = np.array([[0, 1, 7]], dtype=np.int32)  # hostile: an index past the vertices
    out["scene_bad_index.bin"] = _encode_scene([bad], False, _BG, _LIGHT, False, [], True)
    i, j, k = np.meshgrid(np.arange(4), np.arange(3), np.arange(2), indexing="ij")
    vol = (100 * i + 10 * j + k).astype(np.float64)
    opts = {
        "col1": np.array([[0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0]]),
        "rlim1": (0.0, 321.0),
        "col2": np.array([[1.0, 0.0, 0.0, 1.0]]),
        "rlim2": (200.0, 321.0),
        "alpha": 0.5,
        "cross": False,
        "main": "frame",
        "bg": (1.0, 1.0, 0.9, 1.0),
        "spacing": (1.0, 1.0, 2.0),
        "layout": "clockwise",
        "width": 400,
    }
    out["slices.bin"] = _encode_slices(vol, vol, [1, 2, 0, 0], opts)
    return out


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for name, data in frames().items():
        (OUT / name).write_bytes(data)
        print(f"{OUT / name}: {len(data)} bytes", file=sys.stderr)


if __name__ == "__main__":
    main()
