"""draw_scene's view arguments, checked once for every engine (the standard renderer, the
viewer, the browser page and the notebook widget), and the scene as the native view setup
(``render_prepare``) takes it.

:func:`check_view` checks the arguments that set the first view (light, ``screen``, ``scale``,
``r_mat``, perspective ``distance``, limits, ``aspect``, ``fill``, ``depth``); the functions it
uses check one argument each, with one message wherever the argument is taken.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._colors import to_rgba
from ._scene import Points3D, Triangles3D

__all__ = [
    "MAX_SIDE",
    "ScreenSpec",
    "ViewArgs",
    "as_distance",
    "as_flag",
    "as_light",
    "as_lim",
    "as_polynum",
    "as_screen",
    "as_size",
    "as_unit",
    "check_view",
    "mesh_dict",
    "one_color",
    "points_dict",
    "u8",
]

ScreenSpec = Union[Mapping[str, float], Sequence[tuple[str, float]]]

#: The largest picture side, in pixels.
MAX_SIDE = 16384

#: misc3d's first rotations (``screen``).
DEFAULT_SCREEN = {"z": 40, "x": -60}


def as_light(light: ArrayLike) -> list[float]:
    try:
        a = np.asarray(light, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"light: expected 3 or 4 numbers, got {light!r}") from None
    if a.ndim != 1 or len(a) not in (3, 4):
        raise ValueError(
            f"light: expected a direction of 3 numbers and an optional intensity (3 or 4 "
            f"numbers), got shape {a.shape}"
        )
    if not np.isfinite(a).all():
        raise ValueError("light: entries must be finite")
    if not np.any(a[:3]):
        raise ValueError("light: the direction must not be zero")
    if len(a) == 4 and a[3] < 0:
        raise ValueError(f"light: the intensity (4th element) must be >= 0, got {a[3]}")
    return [float(x) for x in a]


def as_screen(screen: ScreenSpec) -> list[tuple[str, float]]:
    if isinstance(screen, Mapping):
        items = list(screen.items())
    elif isinstance(screen, (list, tuple)):
        items = []
        for e in screen:
            if not (isinstance(e, (list, tuple)) and len(e) == 2):
                raise ValueError(
                    f"screen: expected (axis, angle) pairs such as ('z', 40), got {e!r}"
                )
            items.append((e[0], e[1]))
    else:
        raise TypeError(
            "screen: expected a dict such as {'z': 40, 'x': -60} or a list of (axis, angle) "
            f"pairs, got {type(screen).__name__}"
        )
    out = []
    for axis, angle in items:
        if axis not in ("x", "y", "z"):
            raise ValueError(f"screen: unknown rotation axis {axis!r}; expected 'x', 'y' or 'z'")
        try:
            ang = float(angle)
        except (TypeError, ValueError):
            raise TypeError(
                f"screen: the angle for {axis!r} must be a number, got {angle!r}"
            ) from None
        if not np.isfinite(ang):
            raise ValueError(f"screen: the angle for {axis!r} must be finite")
        out.append((str(axis), ang))
    return out


def as_lim(lim: ArrayLike | None, arg: str) -> tuple[float, float] | None:
    if lim is None:
        return None
    a = np.asarray(lim, dtype=np.float64)
    if a.shape != (2,) or not np.isfinite(a).all() or a[1] < a[0]:
        raise ValueError(f"{arg}: expected (min, max) with min <= max, got {lim!r}")
    return (float(a[0]), float(a[1]))


def as_size(v: Any, arg: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{arg}: expected an integer number of pixels, got {v!r}")
    if not 1 <= int(v) <= MAX_SIDE:
        raise ValueError(f"{arg}: must lie in [1, {MAX_SIDE}], got {v}")
    return int(v)


def one_color(spec: Any, arg: str) -> list[float]:
    c = to_rgba(spec, arg)
    if len(c) != 1:
        raise ValueError(f"{arg}: expected one colour, got {len(c)}")
    return [float(x) for x in c[0]]


def u8(c: Sequence[float]) -> list[int]:
    return [int(np.floor(255.0 * min(max(x, 0.0), 1.0) + 0.5)) for x in c]


def mesh_dict(t: Triangles3D) -> dict[str, Any]:
    v = t.vertices
    v = np.ascontiguousarray(v) if v.dtype in (np.float32, np.float64) else v.astype(np.float64)
    return {
        "vertices": v,
        "faces": t.faces,
        "color": np.ascontiguousarray(t.color, dtype=np.float64),
        "color2": None if t.color2 is None else np.ascontiguousarray(t.color2, dtype=np.float64),
        "alpha": np.ascontiguousarray(t.alpha, dtype=np.float64),
        "fill": bool(t.fill),
        "col_mesh": None
        if t.col_mesh is None
        else np.ascontiguousarray(t.col_mesh, dtype=np.float64),
        "smooth": int(t.smooth),
        "material": tuple(float(x) for x in t.material.as_tuple()),
    }


def points_dict(p: Points3D) -> dict[str, Any]:
    return {
        "positions": p.positions,
        "colors": np.ascontiguousarray(p.colors, dtype=np.float64),
        "alphas": np.ascontiguousarray(p.alphas, dtype=np.float64),
        "radius": float(p.radius),
        "sprites": bool(p.sprites),
    }


def as_polynum(polynum: Any) -> int:
    """draw_scene's ``polynum`` (checked; it has no effect on the picture)."""
    if isinstance(polynum, bool) or not isinstance(polynum, (int, np.integer)) or polynum < 1:
        raise ValueError(f"polynum: expected a positive integer, got {polynum!r}")
    return int(polynum)


def as_flag(name: str, value: Any) -> bool:
    """``value`` as a bool; anything but ``True``/``False`` raises a ``TypeError``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def as_unit(name: str, value: Any) -> float:
    """A number in [0, 1] for the argument ``name`` (``distance``, ``depth``)."""
    try:
        d = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a number in [0, 1], got {value!r}") from None
    if not 0 <= d <= 1:
        raise ValueError(f"{name}: must lie in [0, 1], got {value}")
    return d


def as_distance(distance: Any) -> float | None:
    """The perspective ``distance`` in [0, 1], or ``None`` (the engine's default: 0.2 with
    ``perspective``, else 0, or the picture's own for ``add``)."""
    return None if distance is None else as_unit("distance", distance)


class ViewArgs(NamedTuple):
    """draw_scene's view arguments, checked and normalised by :func:`check_view`."""

    light: list[float]
    screen: list[tuple[str, float]]
    scale: bool
    perspective: bool
    fill: bool
    aspect: NDArray[np.float64]
    lims: list[tuple[float, float] | None]
    r_mat: NDArray[np.float64] | None
    distance: float | None
    depth: float

    def default_distance(self) -> float:
        """``distance``, or 0.2 with ``perspective`` and 0 without where it was not given."""
        if self.distance is not None:
            return self.distance
        return 0.2 if self.perspective else 0.0


def check_view(
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: Any = True,
    r_mat: ArrayLike | None = None,
    perspective: Any = False,
    distance: Any = None,
    fill: Any = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    depth: Any = 0,
) -> ViewArgs:
    """Checks the view arguments every engine takes, in one order, with one message each.

    Raises
    ------
    TypeError, ValueError
        For a bad argument; the message names it.
    """
    lt = as_light(light)
    scr = as_screen(DEFAULT_SCREEN if screen is None else screen)
    sc = as_flag("scale", scale)
    fl = as_flag("fill", fill)
    persp = as_flag("perspective", perspective)
    asp = np.asarray(aspect, dtype=np.float64)
    if asp.shape != (2,) or not (np.isfinite(asp).all() and (asp > 0).all()):
        raise ValueError(f"aspect: expected two positive numbers, got {aspect!r}")
    lims = [as_lim(xlim, "xlim"), as_lim(ylim, "ylim"), as_lim(zlim, "zlim")]
    dep = as_unit("depth", depth)
    dist = as_distance(distance)
    rm = None
    if r_mat is not None:
        rm = np.asarray(r_mat, dtype=np.float64)
        if rm.shape != (4, 4) or not np.isfinite(rm).all():
            raise ValueError(f"r_mat: expected a finite 4x4 matrix, got shape {rm.shape}")
    return ViewArgs(lt, scr, sc, persp, fl, asp, lims, rm, dist, dep)
