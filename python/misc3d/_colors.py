"""Colour specifications and R's palettes."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._limits import check_output

__all__ = [
    "ColorArg",
    "ColorFunction",
    "ColorSpec",
    "to_rgba",
    "resolve_colors",
    "colormap",
    "colormap_colors",
    "heat_colors",
    "terrain_colors",
    "topo_colors",
    "rainbow",
    "gray_colors",
    "cm_colors",
    "color_names",
]

ColorSpec = Union[str, Sequence[float], Sequence[Any], NDArray[Any]]

#: A colour function ``f(x, y, z)`` of the triangle midpoints returning one colour or one per
#: triangle; a matplotlib ``Colormap`` (also callable) or one of the palette functions.
ColorFunction = Callable[..., Any]

#: What a mesh's ``color``, ``color2`` and ``col_mesh`` take: a colour, a sequence of colours,
#: a colour function or a colour map (a matplotlib ``Colormap`` or its name, or a palette
#: function such as :func:`heat_colors`).
ColorArg = Union[ColorSpec, ColorFunction]


def _from_array(arr: NDArray[Any], arg: str) -> NDArray[np.float64]:
    a = np.asarray(arr, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] not in (3, 4):
        raise ValueError(f"{arg}: colour arrays must have shape (n, 3) or (n, 4), got {a.shape}")
    if not (np.isfinite(a).all() and (a >= 0).all() and (a <= 1).all()):
        raise ValueError(f"{arg}: RGB(A) components must lie in [0, 1]")
    if a.shape[1] == 3:
        a = np.concatenate([a, np.ones((len(a), 1))], axis=1)
    return np.ascontiguousarray(a)


def _cmap(name: str, n: int) -> NDArray[np.float64] | None:
    try:
        import matplotlib
    except ImportError:
        return None
    try:
        cmap = matplotlib.colormaps[name]
    except KeyError:
        return None
    return np.asarray(cmap(np.linspace(0, 1, max(n, 1))), dtype=np.float64)


def to_rgba(spec: Any, arg: str = "color") -> NDArray[np.float64]:
    """Converts one colour or a sequence of colours into an ``(n, 4)`` float RGBA array.

    Parameters
    ----------
    spec : str, tuple, sequence or array
        A name (R's colour names, CSS names R lacks), ``"#RRGGBB"``/``"#RRGGBBAA"``, an RGB or
        RGBA tuple of floats in [0, 1], a sequence of those, or an ``(n, 3)``/``(n, 4)`` array.
    arg : str
        The argument's name for error messages.

    Raises
    ------
    ValueError
        For an unknown colour name (the message names it) or components outside [0, 1].
    """
    if isinstance(spec, str):
        return np.asarray(_native.parse_colors([spec], arg))
    if isinstance(spec, np.ndarray) and spec.dtype.kind in "fiu":
        return _from_array(spec, arg)
    if isinstance(spec, (list, tuple)):
        if len(spec) == 0:
            raise ValueError(f"{arg}: empty colour sequence")
        if all(isinstance(s, str) for s in spec):
            return np.asarray(_native.parse_colors(list(spec), arg))
        if all(isinstance(s, (int, float, np.number)) and not isinstance(s, bool) for s in spec):
            return _from_array(np.asarray(spec, dtype=np.float64), arg)
        return np.concatenate([to_rgba(s, arg) for s in spec], axis=0)
    if isinstance(spec, np.ndarray) and spec.dtype.kind in "US":
        return np.asarray(_native.parse_colors([str(s) for s in spec.ravel()], arg))
    if isinstance(spec, np.ndarray) and spec.dtype == object:
        return to_rgba(list(spec.ravel()), arg)
    raise TypeError(f"{arg}: cannot interpret {type(spec).__name__} as a colour")


def resolve_colors(
    spec: Any,
    n: int,
    arg: str,
    midpoints: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Resolves a colour spec for a mesh of ``n`` triangles into a ``(1, 4)`` or ``(n, 4)``
    array.

    A callable is evaluated at the triangle midpoints, ``spec(x, y, z)`` with three ``(n,)``
    arrays, and returns one colour or ``n``. A colour map (a matplotlib ``Colormap`` or its
    name, or a palette function such as :func:`heat_colors`) colours each triangle by the
    ``z`` of its midpoint, normalised over the mesh's range (as matplotlib's ``plot_surface``
    does with ``cmap``)."""
    cmap = colormap(spec)
    if cmap is not None:
        if midpoints is None:
            raise ValueError(f"{arg}: a colour map needs the triangle midpoints")
        return colormap_colors(cmap, midpoints[:, 2])
    if callable(spec) and not isinstance(spec, str):
        if midpoints is None:
            raise ValueError(f"{arg}: a colour function needs the triangle midpoints")
        out = spec(midpoints[:, 0], midpoints[:, 1], midpoints[:, 2])
        rgba = to_rgba(out if not isinstance(out, str) else [out], arg)
        if len(rgba) not in (1, n):
            raise ValueError(
                f"{arg}: the colour function returned {len(rgba)} colours for {n} triangles"
            )
        return rgba
    rgba = to_rgba(spec, arg)
    rgba.setflags(write=False)
    return rgba


def _alpha_arg(alpha: float | None) -> float | None:
    if alpha is None:
        return None
    a = float(alpha)
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"alpha: must lie in [0, 1], got {alpha}")
    return a


def _n_arg(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n: expected an integer >= 0, got {n!r}")
    # (a Python str of 9 characters per colour, and its list slot)
    check_output("n", 72.0 * int(n), f"{n} palette colours")
    return int(n)


#: The Parameters and Returns sections of R's palettes' docstrings (``_palette_doc``).
_PALETTE_SECTIONS = """
    Parameters
    ----------
    n : int
        How many colours (``n >= 0``).
    alpha : float, optional
        An opacity in [0, 1] appended to each colour as ``#RRGGBBAA``; ``None`` gives ``#RRGGBB``.

    Returns
    -------
    list of str
        ``n`` hex colours, exactly R's.
"""


_Palette = TypeVar("_Palette", bound=Callable[..., list[str]])


def _palette_doc(f: _Palette) -> _Palette:
    """Puts the palettes' shared sections between ``f``'s summary and its examples."""
    if not f.__doc__:  # python -OO
        return f
    summary, examples = f.__doc__.split("\n\n", 1)
    f.__doc__ = summary + "\n" + _PALETTE_SECTIONS + "\n    " + examples.lstrip()
    return f


@_palette_doc
def heat_colors(n: int, alpha: float | None = None) -> list[str]:
    """R's ``heat.colors(n)``: ``n`` hex colours from red through yellow to white.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.heat_colors(3)
    ['#FF0000', '#FF8000', '#FFFF00']
    >>> misc3d.heat_colors(2, alpha=0.5)
    ['#FF000080', '#FFFF0080']
    """
    return list(_native.palette("heat", _n_arg(n), _alpha_arg(alpha)))


@_palette_doc
def terrain_colors(n: int, alpha: float | None = None) -> list[str]:
    """R's ``terrain.colors(n)``: ``n`` hex colours, green through brown to white.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.terrain_colors(4)
    ['#00A600', '#E6E600', '#ECB176', '#F2F2F2']
    """
    return list(_native.palette("terrain", _n_arg(n), _alpha_arg(alpha)))


@_palette_doc
def topo_colors(n: int, alpha: float | None = None) -> list[str]:
    """R's ``topo.colors(n)``: ``n`` hex colours, blue through green and yellow to tan.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.topo_colors(4)
    ['#4C00FF', '#00E5FF', '#00FF4D', '#FFFF00']
    """
    return list(_native.palette("topo", _n_arg(n), _alpha_arg(alpha)))


@_palette_doc
def rainbow(n: int, alpha: float | None = None) -> list[str]:
    """R's ``rainbow(n)``: ``n`` hex colours, hues around the colour wheel, red first.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.rainbow(4)
    ['#FF0000', '#80FF00', '#00FFFF', '#8000FF']
    """
    return list(_native.palette("rainbow", _n_arg(n), _alpha_arg(alpha)))


@_palette_doc
def cm_colors(n: int, alpha: float | None = None) -> list[str]:
    """R's ``cm.colors(n)``: ``n`` hex colours, cyan through white to magenta.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.cm_colors(4)
    ['#80FFFF', '#BFFFFF', '#FFBFFF', '#FF80FF']
    """
    return list(_native.palette("cm", _n_arg(n), _alpha_arg(alpha)))


def gray_colors(
    n: int, start: float = 0.3, end: float = 0.9, gamma: float = 2.2, alpha: float | None = None
) -> list[str]:
    """R's ``gray.colors(n, start, end, gamma)``: gamma-corrected greys.

    Parameters
    ----------
    n : int
        How many colours (``n >= 0``).
    start, end : float
        The first and last grey level, in [0, 1] (before the gamma correction).
    gamma : float
        The gamma of the correction.
    alpha : float, optional
        An opacity in [0, 1] appended to each colour as ``#RRGGBBAA``.

    Returns
    -------
    list of str
        ``n`` hex colours, exactly R's.

    Raises
    ------
    ValueError
        If ``start`` or ``end`` lies outside [0, 1].

    Examples
    --------
    >>> import misc3d
    >>> misc3d.gray_colors(3)
    ['#4D4D4D', '#AEAEAE', '#E6E6E6']
    """
    for name, x in (("start", start), ("end", end)):
        if not 0.0 <= x <= 1.0:
            raise ValueError(f"{name}: must lie in [0, 1], got {x}")
    return list(_native.palette("gray", _n_arg(n), _alpha_arg(alpha), start, end, gamma))


def color_names() -> list[str]:
    """Every colour name misc3d knows (R's 657 and the CSS names R lacks).

    Returns
    -------
    list of str
        The names, each usable wherever a colour is accepted (R's meaning wins where CSS
        differs: ``"green"`` is ``#00FF00``).

    Examples
    --------
    >>> import misc3d
    >>> names = misc3d.color_names()
    >>> "green3" in names and "steelblue" in names
    True
    """
    return list(_native.color_names())


def palette_colors(col: Any, arg: str = "col") -> NDArray[np.float64]:
    """A colour list (a spec as in :func:`to_rgba`) or a matplotlib colormap name (256 colours)
    as an ``(n, 4)`` array."""
    if isinstance(col, str):
        try:
            return to_rgba(col, arg)
        except ValueError:
            cm = _cmap(col, 256)
            if cm is None:
                raise
            return cm
    return to_rgba(col, arg)


def _palettes() -> tuple[Callable[..., Any], ...]:
    """misc3d's palette functions that ``color`` also takes as colour maps."""
    return (heat_colors, terrain_colors, topo_colors, rainbow, cm_colors, gray_colors)


def colormap(spec: object) -> Callable[[NDArray[np.float64]], NDArray[np.float64]] | None:
    """A function from values in [0, 1] to ``(n, 4)`` RGBA, where ``spec`` is a colour map:
    a matplotlib ``Colormap``, the name of one that is not also a colour name (``"viridis"``;
    ``"gray"`` and ``"pink"`` stay colours), or one of misc3d's palette functions
    (``heat_colors``, ...; 256 of their colours). ``None`` for anything else."""
    t = type(spec)
    if t.__module__.split(".")[0] == "matplotlib" and hasattr(spec, "N") and callable(spec):
        cm = spec

        def mpl(v: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.asarray(cm(v), dtype=np.float64).reshape(-1, 4)

        return mpl
    if isinstance(spec, str):
        try:
            _native.parse_colors([spec], "color")
            return None
        except ValueError:
            pass
        try:
            import matplotlib
        except ImportError:
            return None
        try:
            named = matplotlib.colormaps[spec]
        except KeyError:
            return None
        return colormap(named)
    inner = getattr(spec, "__wrapped__", spec)  # misc3d.heat_colors is a keyword-checking wrapper
    if callable(spec) and any(inner is p for p in _palettes()):
        table = to_rgba(spec(256))

        def pal(v: NDArray[np.float64]) -> NDArray[np.float64]:
            i = np.clip(np.floor(np.asarray(v) * 256), 0, 255).astype(np.intp)
            return np.ascontiguousarray(table[i])

        return pal
    return None


def colormap_colors(
    cmap: Callable[[NDArray[np.float64]], NDArray[np.float64]], values: ArrayLike
) -> NDArray[np.float64]:
    """``cmap`` at ``values`` normalised to [0, 1] over their finite range (all 0.5 where the
    range is empty), as matplotlib's default ``Normalize`` does."""
    v = np.asarray(values, dtype=np.float64).ravel()
    fin = np.isfinite(v)
    if not fin.any():
        return cmap(np.full(len(v), 0.5))
    lo, hi = float(v[fin].min()), float(v[fin].max())
    t = np.full(len(v), 0.5) if hi <= lo else (v - lo) / (hi - lo)
    return cmap(np.clip(np.where(fin, t, 0.5), 0.0, 1.0))
