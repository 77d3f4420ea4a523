"""The software renderer: draw_scene, Image, lighting (in progress: issue 4)."""

from __future__ import annotations

from typing import Any


class Image:
    """A rendered picture (in progress)."""

    def _repr_png_(self) -> bytes | None:
        return None


def draw_scene(scene: Any, *args: Any, **kwargs: Any) -> Any:
    """Render a scene of meshes."""
    raise NotImplementedError("draw_scene: in progress")


def phong_lighting(*args: Any, **kwargs: Any) -> Any:
    """misc3d's Phong lighting."""
    raise NotImplementedError("phong_lighting: in progress")


def persp_lighting(*args: Any, **kwargs: Any) -> Any:
    """misc3d's persp-like lighting."""
    raise NotImplementedError("persp_lighting: in progress")
