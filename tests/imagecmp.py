"""The one picture-comparison helper of the test suite.

``assert_image_close(actual, ref_png, tol=..., max_frac=...)`` compares an ``(H, W, 4)`` uint8
RGBA picture with a reference PNG: a pixel differs when any channel differs by more than ``tol``
(0-255); the test fails when more than ``max_frac`` of the pixels differ (or the sizes differ).
On failure it writes ``<ref>.new.png`` (the actual picture) and ``<ref>.diff.png`` (differing
pixels in red over a faded copy of the reference) beside the reference. ``UPDATE_SNAPSHOTS=1``
rewrites the reference instead of comparing.

Pictures are compared over white (RGB composited over white, plus the alpha channel), so fully
transparent pixels compare equal whatever their colour channels hold.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from misc3d import _misc3d as _native

__all__ = ["assert_image_close", "read_png", "write_png", "over_white", "image_diff"]

#: Default per-channel tolerance (0-255).
TOL = 24
#: Default largest fraction of differing pixels.
MAX_FRAC = 0.005


def read_png(path: str | os.PathLike[str]) -> NDArray[np.uint8]:
    """Reads a PNG as an ``(H, W, 4)`` uint8 RGBA array."""
    return np.asarray(_native.png_decode(Path(path).read_bytes()))


def write_png(path: str | os.PathLike[str], rgba: NDArray[np.uint8]) -> None:
    """Writes an ``(H, W, 4)`` uint8 RGBA array as PNG."""
    Path(path).write_bytes(bytes(_native.png_encode(np.ascontiguousarray(rgba, dtype=np.uint8))))


def over_white(rgba: NDArray[np.uint8]) -> NDArray[np.float64]:
    """``(H, W, 4)`` float: RGB composited over white (0-255) and the alpha channel."""
    a = rgba[..., 3:4].astype(np.float64) / 255.0
    rgb = rgba[..., :3].astype(np.float64) * a + 255.0 * (1.0 - a)
    return np.concatenate([rgb, rgba[..., 3:4].astype(np.float64)], axis=-1)


def image_diff(actual: NDArray[np.uint8], expected: NDArray[np.uint8], tol: float) -> NDArray[np.bool_]:
    """``(H, W)`` mask of pixels where any channel (over white, and alpha) differs by more than
    ``tol``."""
    d = np.abs(over_white(actual) - over_white(expected))
    return np.asarray(d.max(axis=-1) > tol)


def assert_image_close(
    actual: NDArray[np.uint8],
    ref_png: str | os.PathLike[str],
    tol: float = TOL,
    max_frac: float = MAX_FRAC,
) -> None:
    """Asserts ``actual`` matches the reference PNG within ``tol`` on all but ``max_frac`` of
    the pixels (see the module docstring)."""
    actual = np.ascontiguousarray(actual, dtype=np.uint8)
    ref = Path(ref_png)
    if actual.ndim != 3 or actual.shape[2] != 4:
        raise ValueError(f"actual: expected an (H, W, 4) array, got shape {actual.shape}")
    if os.environ.get("UPDATE_SNAPSHOTS") == "1":
        ref.parent.mkdir(parents=True, exist_ok=True)
        write_png(ref, actual)
        return
    if not ref.exists():
        write_png(ref.with_suffix(".new.png"), actual)
        raise AssertionError(
            f"reference {ref} is missing; wrote {ref.with_suffix('.new.png')} "
            "(run with UPDATE_SNAPSHOTS=1 to accept it)"
        )
    expected = read_png(ref)
    if expected.shape != actual.shape:
        write_png(ref.with_suffix(".new.png"), actual)
        raise AssertionError(f"size differs: actual {actual.shape}, reference {expected.shape}")
    bad = image_diff(actual, expected, tol)
    frac = float(bad.mean())
    if frac > max_frac:
        write_png(ref.with_suffix(".new.png"), actual)
        faded = (over_white(expected)[..., :3] * 0.3 + 255 * 0.7).astype(np.uint8)
        diff = np.concatenate([faded, np.full(faded.shape[:2] + (1,), 255, np.uint8)], axis=-1)
        diff[bad] = [255, 0, 0, 255]
        write_png(ref.with_suffix(".diff.png"), diff)
        raise AssertionError(
            f"{ref.name}: {frac:.2%} of pixels differ by more than {tol} (allowed "
            f"{max_frac:.2%}); wrote {ref.with_suffix('.new.png').name} and "
            f"{ref.with_suffix('.diff.png').name}"
        )
