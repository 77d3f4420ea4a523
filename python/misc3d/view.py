"""The interactive viewer (in progress: issue 5)."""

from __future__ import annotations

from typing import Any


class Viewer:
    """Handle of an open viewer window (in progress)."""


def draw_scene_view(scene: Any, *args: Any, **kwargs: Any) -> Any:
    """``draw_scene(..., engine="view")``."""
    raise NotImplementedError("draw_scene_view: in progress")


def show() -> None:
    """Block until every viewer window is closed."""


def main() -> None:
    """The ``misc3d-view`` console script."""
    raise SystemExit("misc3d-view: in progress")
