"""The test fields, written once: the seed's ``nmix3`` density and the ``ball`` of misc3d's
examples (``examples/_common.py`` holds the examples' own copy; the benchmarks' volumes are in
``shared/bench/volumes.py``)."""

from __future__ import annotations

import numpy as np


def dnorm(x: np.ndarray, m: float, s: float) -> np.ndarray:
    """R's ``dnorm(x, m, s)``."""
    return np.exp(-0.5 * ((x - m) / s) ** 2) / (s * np.sqrt(2 * np.pi))


def nmix3(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, m: float = 0.5, s: float = 0.5
) -> np.ndarray:
    """The seed's ``nmix3(x, y, z, m, s)``: a mixture of three normal densities (misc3d's
    examples use ``m = s = 0.5``)."""
    return (
        0.4 * dnorm(x, m, s) * dnorm(y, m, s) * dnorm(z, m, s)
        + 0.3 * dnorm(x, -m, s) * dnorm(y, -m, s) * dnorm(z, -m, s)
        + 0.3 * dnorm(x, m, s) * dnorm(y, -1.5 * m, s) * dnorm(z, m, s)
    )


def nmix3_volume(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x, v)``: the grid ``linspace(-2, 2, n)`` and ``nmix3`` on its cube."""
    x = np.linspace(-2, 2, n)
    g = np.meshgrid(x, x, x, indexing="ij")
    return x, nmix3(*g)


def ball(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """misc3d's ``function(x, y, z) x^2 + y^2 + z^2``."""
    return x**2 + y**2 + z**2
