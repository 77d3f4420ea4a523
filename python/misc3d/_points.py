"""``Points3D``: coloured points or round sprites (what :func:`image3d` produces)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Points3D"]


class Points3D:
    """Points with per-point colours and alphas, drawn as round sprites or single pixels.

    Parameters
    ----------
    positions : (K, 3) array_like
        Point coordinates.
    colors : (K, 4) or (1, 4) array_like
        RGBA colours in [0, 1].
    alphas : (K,) or (1,) array_like
        Opacities in [0, 1] (multiplied with the colours' own alpha).
    radius : float
        Sprite radius in data units.
    sprites : bool
        Round sprites of ``radius`` (True) or points (False).

    Examples
    --------
    :func:`image3d` makes them; a scene may mix points and meshes:

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 20)
    >>> v = np.exp(-np.add.outer(np.add.outer(x**2, x**2), x**2))
    >>> pts = misc3d.image3d(v, x, x, x, engine="none")
    >>> isinstance(pts, misc3d.Points3D), pts.positions.shape[1]
    (True, 3)
    """

    __slots__ = ("positions", "colors", "alphas", "radius", "sprites")

    def __init__(
        self,
        positions: ArrayLike,
        colors: ArrayLike,
        alphas: ArrayLike = 1.0,
        radius: float = 1.0,
        sprites: bool = True,
    ) -> None:
        p = np.ascontiguousarray(positions, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"positions: expected a (K, 3) array, got shape {p.shape}")
        c = np.ascontiguousarray(np.atleast_2d(np.asarray(colors, dtype=np.float64)))
        if c.shape[1] != 4 or len(c) not in (1, len(p)):
            raise ValueError(f"colors: expected (1, 4) or ({len(p)}, 4), got {c.shape}")
        a = np.ascontiguousarray(np.atleast_1d(np.asarray(alphas, dtype=np.float64)))
        if a.ndim != 1 or len(a) not in (1, len(p)):
            raise ValueError(f"alphas: expected 1 or {len(p)} values, got shape {a.shape}")
        if not np.all((a >= 0) & (a <= 1)):
            raise ValueError("alphas: values must lie in [0, 1]")
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"radius: must be a positive number, got {radius}")
        for arr in (p, c, a):
            arr.setflags(write=False)
        self.positions: NDArray[np.float64] = p
        self.colors: NDArray[np.float64] = c
        self.alphas: NDArray[np.float64] = a
        self.radius = float(radius)
        self.sprites = bool(sprites)

    def __len__(self) -> int:
        return len(self.positions)

    def __repr__(self) -> str:
        kind = "sprites" if self.sprites else "points"
        return f"Points3D({len(self)} {kind}, radius={self.radius:g})"

    def bounds(self) -> NDArray[np.float64]:
        """``(2, 3)`` array of the minimum and maximum coordinates."""
        if len(self.positions) == 0:
            return np.full((2, 3), np.nan)
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    def _repr_png_(self) -> bytes | None:
        from ._engines import repr_png

        return repr_png(self)

    def _props(self) -> dict[str, Any]:
        return {"radius": self.radius, "sprites": self.sprites}
