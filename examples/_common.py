"""What the example scripts share: the Example record and the seed's test functions."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np


@dataclasses.dataclass
class Example:
    """One example of misc3d's manual.

    ``run()`` returns either ``(scene, draw_scene_kwargs)`` — the picture is
    ``misc3d.draw_scene(scene, **kwargs)`` — or a finished ``misc3d.Image``.
    """

    name: str
    r_code: str
    run: Callable[[], Any]
    ref: str | None = None  # misc3d's picture in tests/reference/images/


def dnorm(x: np.ndarray, m: float, s: float) -> np.ndarray:
    """R's ``dnorm(x, m, s)``."""
    return np.exp(-0.5 * ((x - m) / s) ** 2) / (s * np.sqrt(2 * np.pi))


def nmix3(x: np.ndarray, y: np.ndarray, z: np.ndarray, m: float, s: float) -> np.ndarray:
    """The seed's mixture of three tri-variate normal densities."""
    return (
        0.4 * dnorm(x, m, s) * dnorm(y, m, s) * dnorm(z, m, s)
        + 0.3 * dnorm(x, -m, s) * dnorm(y, -m, s) * dnorm(z, -m, s)
        + 0.3 * dnorm(x, m, s) * dnorm(y, -1.5 * m, s) * dnorm(z, m, s)
    )


def ball(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``f <- function(x, y, z) x^2 + y^2 + z^2``."""
    return x**2 + y**2 + z**2


def example(name: str, r_code: str, ref: str | None = None) -> Callable[[Callable[[], Any]], Example]:
    """Decorator turning a function into an :class:`Example`."""

    def wrap(fn: Callable[[], Any]) -> Example:
        return Example(name, r_code.strip(), fn, ref)

    return wrap
