"""Engine dispatch: one place decides what ``engine=`` does for every drawing function.

It also holds what every public function shares about its arguments: the check that refuses
unknown keywords (naming the public function and suggesting the nearest valid name) and the
``stacklevel`` that makes warnings point at the user's line.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import os
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any, TypeVar, Union, cast

if TYPE_CHECKING:
    from ._points import Points3D
    from ._render import Image
    from ._triangles import Triangles3D
    from .view import Viewer

__all__ = [
    "ENGINES",
    "RENDER_ARGS",
    "VIEW_ARGS",
    "check_render_args",
    "normalize_engine",
    "render",
    "repr_png",
    "strict_keywords",
    "unexpected_keyword",
    "user_stacklevel",
]

#: Accepted engine names and the canonical engine each means.
ENGINES = {
    "view": "view",
    "rgl": "view",
    "standard": "standard",
    "grid": "standard",
    "none": "none",
    "notebook": "notebook",
}

#: The ``draw_scene`` arguments that drawing functions pass on to the engine (``**render_args``).
RENDER_ARGS = frozenset(
    {
        "light", "screen", "scale", "r_mat", "perspective", "distance", "fill", "xlim", "ylim",
        "zlim", "aspect", "col_mesh", "polynum", "lighting", "col_bg", "depth", "width",
        "height", "file",
    }
)  # fmt: skip

#: Arguments only the viewer takes (``engine="view"``).
VIEW_ARGS = frozenset({"bbox"})

#: A scene, what ``engine="none"`` returns.
Scene = Union["Triangles3D", "Points3D", "list[Any]"]

_PKG_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def user_stacklevel() -> int:
    """The ``stacklevel`` for :func:`warnings.warn`, called from the function that warns, that
    points at the first caller outside the misc3d package (the user's line)."""
    f = sys._getframe(1)
    level = 1
    while f.f_back is not None and os.path.abspath(f.f_code.co_filename).startswith(_PKG_DIR):
        f = f.f_back
        level += 1
    return level


def unexpected_keyword(func: str, name: str, valid: Iterable[str]) -> TypeError:
    """The ``TypeError`` for an unknown keyword ``name`` of the public function ``func``, with
    the nearest valid name (R's dotted spellings such as ``col.mesh`` map to ``col_mesh``)."""
    cands = sorted(set(valid))
    hint: str | None = None
    key = name.replace(".", "_")
    if key != name and key in cands:
        hint = key
    else:
        close = difflib.get_close_matches(key.lower(), cands, n=1, cutoff=0.6)
        hint = close[0] if close else None
    msg = f"{func}() got an unexpected keyword argument {name!r}"
    if hint is not None:
        msg += f"; did you mean {hint!r}?"
    return TypeError(msg)


def _keyword_names(fn: Callable[..., Any]) -> frozenset[str]:
    return frozenset(
        p.name
        for p in inspect.signature(fn).parameters.values()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    )


def check_render_args(
    fn: Callable[..., Any], render_args: Mapping[str, Any], engine: str
) -> None:
    """Refuses ``render_args`` that no engine takes, naming the public function ``fn``.

    Raises
    ------
    TypeError
        For an unknown keyword (with the nearest valid name), or ``bbox`` with an engine other
        than the viewer.
    """
    eng = normalize_engine(engine)
    for k in render_args:
        if k in RENDER_ARGS or (k in VIEW_ARGS and eng in ("view", "none")):
            continue
        if k in VIEW_ARGS:
            raise TypeError(f"{fn.__name__}(): {k!r} is only for engine='view', not {engine!r}")
        raise unexpected_keyword(fn.__name__, k, _keyword_names(fn) | RENDER_ARGS | VIEW_ARGS)


F = TypeVar("F", bound=Callable[..., Any])


def strict_keywords(fn: F) -> F:
    """Wraps a public function without ``**kwargs`` so that an unknown keyword raises a
    ``TypeError`` naming it and suggesting the nearest valid name (Python's own error has no
    suggestion). The signature and docstring are kept."""
    names = _keyword_names(fn)

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        for k in kwargs:
            if k not in names:
                raise unexpected_keyword(fn.__name__, k, names)
        return fn(*args, **kwargs)

    return cast(F, wrapper)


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


def render(
    scene: Any, engine: str, add: Any = False, **render_args: Any
) -> Triangles3D | Points3D | list[Any] | Image | Viewer:
    """Draws ``scene`` with ``engine`` and returns what that engine returns (the scene itself
    for ``"none"``, an ``Image`` for ``"standard"``, a ``Viewer`` for ``"view"``, a
    ``SceneWidget`` for ``"notebook"``)."""
    eng = normalize_engine(engine)
    if eng == "none":
        return cast("Triangles3D | Points3D | list[Any]", scene)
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
    return img._repr_png_()
