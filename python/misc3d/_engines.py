"""Engine dispatch: one place decides what ``engine=`` does for every drawing function."""

from __future__ import annotations

from typing import Any

__all__ = ["ENGINES", "normalize_engine", "render", "repr_png"]

#: Accepted engine names and the canonical engine each means.
ENGINES = {
    "view": "view",
    "rgl": "view",
    "standard": "standard",
    "grid": "standard",
    "none": "none",
    "notebook": "notebook",
}


def normalize_engine(engine: str) -> str:
    """The canonical engine for ``engine`` (``"rgl"`` is ``"view"``, ``"grid"`` is
    ``"standard"``).

    Raises
    ------
    ValueError
        For an unknown engine name.
    """
    try:
        return ENGINES[engine]
    except (KeyError, TypeError):
        raise ValueError(
            f"engine: unknown engine {engine!r}; expected one of {sorted(ENGINES)}"
        ) from None


def render(scene: Any, engine: str, add: Any = False, **render_args: Any) -> Any:
    """Draws ``scene`` with ``engine`` and returns what that engine returns (the scene itself
    for ``"none"``, an ``Image`` for ``"standard"``, a ``Viewer`` for ``"view"``, a
    ``SceneWidget`` for ``"notebook"``)."""
    eng = normalize_engine(engine)
    if eng == "none":
        return scene
    if eng == "standard":
        from ._render import draw_scene

        return draw_scene(scene, add=add, engine="standard", **render_args)
    if eng == "notebook":
        from ._widget import widget

        return widget(scene, add=add, **render_args)
    from .view import draw_scene_view

    return draw_scene_view(scene, add=add, **render_args)


def repr_png(scene: Any) -> bytes | None:
    """PNG bytes of ``scene`` drawn by the software renderer (notebook display)."""
    from ._render import draw_scene

    img = draw_scene(scene, width=400, height=400)
    return img._repr_png_()  # type: ignore[no-any-return]
