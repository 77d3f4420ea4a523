"""Engine dispatch: the one place that decides what ``engine=`` does.

The engines sit above the scene classes and the functions that draw (``contour3d``,
``slices3d``, ``Triangles3D._repr_png_``, ...), which reach them through this module alone:

* :func:`render` draws a scene, :func:`render_slices` slices3d's planes, :func:`repr_png` a
  notebook's picture and :func:`export` writes a file;
* each engine module registers what it draws when it is imported (:func:`provides`; the
  package's ``__init__`` imports them all), so that this module imports none of them;
* where the viewer cannot open a window, :func:`viewer_fallback` says which engine draws
  instead and gives the one warning.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from . import _misc3d as _native
from ._checks import keyword_names, unexpected_keyword, user_stacklevel

__all__ = [
    "ENGINES",
    "RENDER_ARGS",
    "VIEW_ARGS",
    "check_render_args",
    "export",
    "have_anywidget",
    "in_kernel",
    "normalize_engine",
    "provides",
    "render",
    "render_slices",
    "repr_png",
    "viewer_fallback",
    "viewer_unavailable",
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

#: What each engine draws: ``(what, engine)`` -> function. ``what`` is ``"scene"`` (a scene and
#: draw_scene's arguments), ``"slices"`` (slices3d's checked volumes and options) or
#: ``"file"`` (``export_scene``); filled by :func:`provides`.
_PROVIDED: dict[tuple[str, str], Callable[..., Any]] = {}

#: Whether the no-viewer warning was given (once per session).
_WARNED = False

F = TypeVar("F", bound=Callable[..., Any])


def provides(what: str, engine: str) -> Callable[[F], F]:
    """Registers the decorated function as what draws ``what`` with ``engine``."""

    def register(fn: F) -> F:
        _PROVIDED[(what, engine)] = fn
        return fn

    return register


def _provider(what: str, engine: str) -> Callable[..., Any]:
    try:
        return _PROVIDED[(what, engine)]
    except KeyError:  # pragma: no cover - every engine module is imported by misc3d/__init__
        raise RuntimeError(f"no {engine!r} engine for {what} is registered") from None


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


def check_render_args(fn: Callable[..., Any], render_args: Mapping[str, Any], engine: str) -> None:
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
        raise unexpected_keyword(fn.__name__, k, keyword_names(fn) | RENDER_ARGS | VIEW_ARGS)


def in_kernel() -> bool:
    """True inside a Jupyter kernel (IPython with a kernel attached)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and getattr(ip, "kernel", None) is not None


def have_anywidget() -> bool:
    """True where the ``notebook`` extra is installed."""
    try:
        import anywidget  # noqa: F401
    except ImportError:
        return False
    return True


def offscreen() -> bool:
    """``MISC3D_VIEW=offscreen``: viewers run headless."""
    return os.environ.get("MISC3D_VIEW", "") == "offscreen"


def viewer_unavailable() -> str | None:
    """Why the viewer cannot show a window here (``"no viewer built"``, ``"no display"``), or
    ``None`` where it can (a display, or ``MISC3D_VIEW=offscreen``)."""
    if not getattr(_native, "HAS_VIEWER", False):
        return "no viewer built"
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and not offscreen():
        return "no display"
    return None


def viewer_fallback(what: str, why: str) -> str:
    """The engine that draws ``what`` (``"the scene is"``, ``"slices3d's planes are"``) where the
    viewer is unavailable (``why``): the notebook widget in a Jupyter kernel with anywidget,
    otherwise the software renderer, announced by a warning (once per session)."""
    global _WARNED
    if in_kernel() and have_anywidget():
        return "notebook"
    if not _WARNED:
        warnings.warn(
            f'engine="view": {why}; {what} drawn by the software renderer instead (set '
            "MISC3D_VIEW=offscreen for headless viewer screenshots)",
            RuntimeWarning,
            stacklevel=user_stacklevel(),
        )
        _WARNED = True
    return "standard"


def render(scene: Any, engine: str, add: Any = False, **render_args: Any) -> Any:
    """Draws ``scene`` with ``engine`` and returns what that engine returns (the scene itself
    for ``"none"``, an ``Image`` for ``"standard"``, a ``Viewer`` for ``"view"``, a
    ``SceneWidget`` for ``"notebook"``)."""
    eng = normalize_engine(engine)
    if eng == "none":
        return scene
    return _provider("scene", eng)(scene, add=add, **render_args)


def render_slices(a1: Any, a2: Any, index: list[int], opts: dict[str, Any], engine: str) -> Any:
    """slices3d's planes of the checked volumes ``a1`` (and ``a2``) drawn with ``engine``."""
    eng = normalize_engine(engine)
    if eng == "view":
        why = viewer_unavailable()
        if why is not None:
            eng = viewer_fallback("slices3d's planes are", why)
    return _provider("slices", eng)(a1, a2, index, opts)


def repr_png(scene: Any) -> bytes | None:
    """PNG bytes of ``scene`` drawn by the software renderer (a notebook's display)."""
    img = render(scene, "standard", width=400, height=400)
    return img._repr_png_()  # type: ignore[no-any-return]


def export(scene: Any, path: Any, **options: Any) -> str:
    """``export_scene(scene, path, **options)``: the file writer."""
    return _provider("file", "export")(scene, path, **options)  # type: ignore[no-any-return]
