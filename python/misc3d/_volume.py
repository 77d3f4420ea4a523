"""image3d and slices3d (in progress: issue 6)."""

from __future__ import annotations

from typing import Any


def image3d(v: Any, *args: Any, **kwargs: Any) -> Any:
    """Points/sprites on a 3D grid, transparent by value."""
    raise NotImplementedError("image3d: in progress")


def slices3d(vol1: Any, *args: Any, **kwargs: Any) -> Any:
    """Orthogonal slices of a 3D/4D volume."""
    raise NotImplementedError("slices3d: in progress")
