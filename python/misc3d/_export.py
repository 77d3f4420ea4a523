"""export_scene (in progress)."""

from __future__ import annotations

from typing import Any


def export_scene(scene: Any, path: str, format: str | None = None) -> str:
    """Write a scene to a file."""
    raise NotImplementedError("export_scene: in progress")
