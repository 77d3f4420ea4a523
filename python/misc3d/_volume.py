"""Volumes you can look inside: :func:`image3d` (points on a grid, transparent by value) and
:func:`slices3d` (three orthogonal planes through a point, with an optional overlay volume).

The numeric work (quantiles, binning, slice extraction, colour mapping, the three-plane picture)
runs in the Rust core with the GIL released; volumes cross without copies in their own dtype and
memory order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _engines
from . import _misc3d as _native
from ._checks import grid, volume
from ._colors import ColorSpec, gray_colors, heat_colors, palette_colors, to_rgba
from ._image import Image
from ._interop import from_dataarray, is_dataarray
from ._limits import check_output
from ._scene import Points3D

if TYPE_CHECKING:
    from .view import Viewer

__all__ = ["image3d", "slices3d", "plane_layout", "image3d_bins"]

#: The seed used when ``jitter=True`` (any int passed as ``jitter`` is used as the seed).
JITTER_SEED = 20070101

def _volume(v: Any, arg: str, ndims: tuple[int, ...]) -> NDArray[Any]:
    """``v`` as a numpy array the core reads in place (native dtype, any strides)."""
    return volume(v, arg, ndims, nonempty=True)


def _labelled(
    v: Any, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None, arg: str
) -> tuple[Any, ArrayLike | None, ArrayLike | None, ArrayLike | None]:
    """An ``xarray.DataArray``'s values and coordinates (as the grids not given); a
    ``numpy.ma.MaskedArray``'s values with NaN where masked (not drawn)."""
    if is_dataarray(v):
        v, x, y, z = from_dataarray(v, x, y, z, arg)
    if isinstance(v, np.ma.MaskedArray):
        v = np.ma.filled(v.astype(np.float64), np.nan)
    return v, x, y, z


def _limits(lim: Any, arg: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in lim)
    except (TypeError, ValueError):
        raise ValueError(f"{arg}: expected two numbers (min, max), got {lim!r}") from None
    if math.isnan(lo) or math.isnan(hi) or hi < lo:
        raise ValueError(f"{arg}: expected (min, max) with min <= max, got ({lo}, {hi})")
    return lo, hi


def image3d_bins(
    v: NDArray[Any], vlim: tuple[float, float], ncol: int, breaks: Sequence[float] | None = None
) -> NDArray[np.int64]:
    """misc3d's colour index (0-based) of each value of ``v``, ``-1`` where it is not drawn: the
    numpy form of ``floor((nc - 1e-5) * (v - vlim[0]) / diff(vlim) + 1e-7)`` (or the bin of
    ``breaks``), for checking and for users who want the bins themselves."""
    x = np.asarray(v, dtype=np.float64)
    if breaks is None:
        lo, hi = vlim
        with np.errstate(invalid="ignore", divide="ignore"):
            z = (x - lo) / (hi - lo)
            zi = np.floor((ncol - 1e-5) * z + 1e-7)
        ok = (zi >= 0) & (zi < ncol)
    else:
        b = np.asarray(breaks, dtype=np.float64)
        zi = np.searchsorted(b, x, side="left") - 1.0
        zi = np.where(x == b[0], 0, zi)
        ok = (x >= b[0]) & (x <= b[-1])
    return np.where(ok, zi, -1).astype(np.int64)


def image3d(
    v: ArrayLike,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    vlim: Sequence[float] | None = None,
    col: ColorSpec | None = None,
    alpha_power: float = 2,
    alpha: ArrayLike | None = None,
    breaks: Sequence[float] | None = None,
    sprites: bool = True,
    jitter: bool | int = False,
    radius: float | None = None,
    add: bool | Image | Viewer = False,
    engine: str = "view",
    **render_args: Any,
) -> Points3D | Image | Viewer:
    """Points or round sprites at the grid points of a 3D array whose values lie in ``vlim``,
    coloured and made transparent by value (misc3d's ``image3d``).

    Parameters
    ----------
    v : (nx, ny, nz) array_like
        The values, any real dtype and memory order; axis 0 is x.
    x, y, z : (nx,), (ny,), (nz,) array_like, optional
        Strictly increasing grid coordinates; default ``0..n-1``.
    vlim : (2,) sequence of float, optional
        The values drawn; default the 0.9 and 1.0 quantiles of ``v`` ignoring NaN (R type 7).
        Values outside are not drawn.
    col : colour list, optional
        The bin colours; default ``heat_colors(256)``. A matplotlib colormap name also works.
    alpha_power : float
        Alphas ``((1..nc) / nc) ** alpha_power`` when ``alpha`` is not given.
    alpha : (nc,) array_like, optional
        One alpha in [0, 1] per colour.
    breaks : (nc + 1,) sequence of float, optional
        Strictly increasing bin edges (bin ``b`` holds ``breaks[b] < v <= breaks[b+1]``, the first
        bin also ``breaks[0]``), overriding the equal bins over ``vlim``.
    sprites : bool
        Round sprites of ``radius`` (True) or points (False).
    jitter : bool or int
        Add uniform noise of a fifth of the smallest grid step (R's ``jitter()`` amount); an int
        is the seed (``True`` uses the fixed seed ``20070101``), so pictures are reproducible.
    radius : float, optional
        Sprite radius; default the smallest grid step (1 for a one-point grid).
    add : bool or scene
        Add to the current picture/window (see the engines).
    engine : {"view", "standard", "none"}
        ``"none"`` returns the :class:`Points3D`; otherwise it is drawn.
    **render_args
        Passed to the engine (``draw_scene`` arguments for ``"standard"``).

    Returns
    -------
    Points3D, Image or Viewer
        What the engine returns.

    Raises
    ------
    ValueError
        For a non-3D ``v``, grids of the wrong length, ``breaks`` of the wrong length, alphas
        outside [0, 1], bad ``vlim``.

    Examples
    --------
    The seed's example, a density shown as translucent sprites:

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 30)
    >>> g = np.meshgrid(x, x, x, indexing="ij")
    >>> v = np.exp(-0.5 * (g[0]**2 + g[1]**2 + g[2]**2))
    >>> pts = misc3d.image3d(v, x, x, x, engine="none")
    >>> bool(pts.positions.shape[0] > 0)
    True
    >>> img = misc3d.image3d(v, x, x, x, jitter=True, engine="standard", width=200, height=200)
    >>> img.width
    200
    """
    eng = _engines.normalize_engine(engine)
    _engines.check_render_args(image3d, render_args, engine)
    v, x, y, z = _labelled(v, x, y, z, "v")
    a = _volume(v, "v", (3,))

    # (at most one point per grid point: position, colour, alpha and bin)
    check_output("v", 80.0 * a.size, f"up to {a.size} points")
    gx, gy, gz = (grid(g, n, name) for g, n, name in zip((x, y, z), a.shape, "xyz"))
    cols = palette_colors(heat_colors(256) if col is None else col, "col")
    nc = len(cols)
    if alpha is None:
        alphas = (np.arange(1, nc + 1) / nc) ** float(alpha_power)
    else:
        alphas = np.atleast_1d(np.asarray(alpha, dtype=np.float64))
        if alphas.ndim != 1 or len(alphas) != nc:
            raise ValueError(f"alpha: expected {nc} values (one per colour), got {alphas.shape}")
    if not np.all((alphas >= 0) & (alphas <= 1)):
        raise ValueError("alpha: values must lie in [0, 1]")
    brk: list[float] | None = None
    if breaks is not None:
        brk = [float(b) for b in np.asarray(breaks, dtype=np.float64).ravel()]
        lim = (brk[0], brk[-1]) if brk else (0.0, 0.0)
    elif vlim is None:
        q = _native.volume_quantiles(a, [0.9, 1.0])
        lim = (q[0], q[1])
    else:
        lim = _limits(vlim, "vlim")
        if not all(math.isfinite(t) for t in lim):
            lim = _native.volume_limits(a, lim, "vlim")
    if isinstance(jitter, bool) or jitter is None:
        seed = JITTER_SEED if jitter else None
    else:
        seed = int(jitter)
        if seed < 0:
            raise ValueError(f"jitter: a seed must be >= 0, got {jitter}")
    pos, bins = _native.image3d_points(a, gx, gy, gz, lim, nc, brk, seed)
    if radius is None:
        steps = [float(np.min(np.diff(g))) for g in (gx, gy, gz) if len(g) > 1]
        radius = min(steps) if steps else 1.0
    pts = Points3D(pos, cols[bins] if len(bins) else cols[:1], alphas[bins] if len(bins) else alphas[:1], radius, sprites)
    return _engines.render(pts, eng, add, **render_args)  # type: ignore[return-value]


def plane_layout(
    shape: Sequence[int],
    spacing: Sequence[float] = (1.0, 1.0, 1.0),
    layout: str = "counterclockwise",
    width: int = 640,
    main: str = "",
) -> dict[str, Any]:
    """Where :func:`slices3d` puts things in its picture: ``{"width", "height", "title",
    "info", "planes"}``, rectangles ``(x, y, w, h)`` in pixels (y down), ``planes`` a list of
    ``(fixed_axis, rect)`` for the upper-left, upper-right and lower-left quadrants."""
    return dict(
        _native.slices3d_layout(
            [int(s) for s in shape[:3]], [float(s) for s in spacing], layout, int(width), main
        )
    )


def _spacing(spacing: Any, shape: tuple[int, ...]) -> list[float]:
    if spacing is None:
        return [1.0, 1.0, 1.0]
    if isinstance(spacing, (int, float, np.number)):
        spacing = [spacing] * 3
    items = list(spacing)
    if len(items) != 3:
        raise ValueError(f"spacing: expected (dx, dy, dz) or three grids, got {len(items)} items")
    out = []
    for s, n, name in zip(items, shape[:3], "xyz"):
        arr = np.asarray(s, dtype=np.float64)
        if arr.ndim == 1 and arr.size > 1:
            g = grid(arr, n, f"spacing ({name} grid)")
            out.append(float((g[-1] - g[0]) / (n - 1)))
        else:
            d = float(arr.reshape(-1)[0]) if arr.size else float("nan")
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"spacing: expected positive numbers, got {s!r} for {name}")
            out.append(d)
    return out


def _index(index: Any, shape: tuple[int, ...]) -> list[int]:
    full = [n // 2 for n in shape[:3]] + [0]
    if len(shape) == 4:
        full[3] = 0
    if index is None:
        return full
    idx = [int(i) for i in index]
    if len(idx) not in (3, 4) or (len(idx) == 4 and len(shape) == 3 and idx[3] != 0):
        raise ValueError(f"index: expected (i, j, k) or (i, j, k, t) within {shape}, got {index!r}")
    idx = idx + [0] * (4 - len(idx))
    dims = list(shape) + [1] * (4 - len(shape))
    for a in range(4):
        if not 0 <= idx[a] < dims[a]:
            raise ValueError(f"index: {tuple(idx)} lies outside the volume of shape {shape}")
    return idx


def slices3d(
    vol1: ArrayLike | None = None,
    vol2: ArrayLike | None = None,
    *,
    rlim1: Sequence[float] = (-math.inf, math.inf),
    rlim2: Sequence[float] | None = None,
    col1: ColorSpec | None = None,
    col2: ColorSpec | None = None,
    main: str = "Three Planes View",
    scale: float = 0.8,
    alpha: float = 1,
    cross: bool = True,
    layout: str = "counterclockwise",
    spacing: float | Sequence[float] | Sequence[ArrayLike] | None = None,
    engine: str = "view",
    index: Sequence[int] | None = None,
    width: int | None = None,
    bg: ColorSpec = "white",
    vol: ArrayLike | None = None,
    col: ColorSpec | None = None,
) -> Viewer | Image | Any:
    """The three orthogonal planes of a 3D or 4D volume through a point (misc3d's
    ``slices3d``), with an optional overlay volume.

    Parameters
    ----------
    vol1 : (nx, ny, nz) or (nx, ny, nz, nt) array_like
        The volume at the bottom (any real dtype and memory order; axis 0 is x). The seed's
        keyword ``vol=`` is accepted.
    vol2 : array_like, optional
        An overlay of ``vol1``'s spatial shape (3D, or 4D with ``vol1``'s ``nt``), drawn where its
        values lie in ``rlim2``.
    rlim1 : (2,) sequence of float
        ``vol1`` values outside are left unpainted; infinite ends mean the data's range.
    rlim2 : (2,) sequence of float, optional
        The same for ``vol2`` (default its range).
    col1 : colour list, optional
        Colours for ``vol1`` (default ``gray_colors(512)``); the seed's ``col=`` is accepted.
    col2 : colour list, optional
        Colours for ``vol2`` (default ``heat_colors(256)``).
    main : str
        Title.
    scale : float
        Size of the picture/panel: the picture is ``round(800 * scale)`` pixels wide.
    alpha : float
        Opacity of the overlay, in [0, 1].
    cross : bool
        Crosshairs through the current point.
    layout : {"counterclockwise", "clockwise"}
        misc3d's layouts (abbreviations allowed): x-y planes lower left; counterclockwise puts
        the y-z planes upper right and the x-z planes upper left, clockwise the other way round.
    spacing : (dx, dy, dz) or three grids, optional
        Voxel size, so anisotropic volumes keep their proportions.
    vol, col : optional
        The seed manual's (misc3d 0.4-1) names of ``vol1`` and ``col1``, accepted as keywords.
    engine : {"view", "standard", "notebook"}
        ``"view"``: the interactive panel (a ``Viewer``); ``"standard"``: an ``Image``;
        ``"notebook"``: the panel in a notebook cell with ipywidgets sliders for the position,
        the time index (4D) and the overlay's alpha (needs ``misc3d[notebook]``).
    index : (i, j, k) or (i, j, k, t), optional
        The current point (0-based); default the centre (and ``t = 0``).
    width : int, optional
        Picture width in pixels (overrides ``scale``).
    bg : colour
        Background (what unpainted voxels show).

    Returns
    -------
    Viewer, Image or the notebook panel
        ``"view"``: the :class:`Viewer` of the window showing the panel (``.screenshot()``,
        ``.wait()``, ``.close()``; headless with ``MISC3D_VIEW=offscreen``); where no window
        can be opened, a warning and the ``Image`` of the standard engine (the notebook panel
        in a Jupyter kernel with anywidget).

    Raises
    ------
    ValueError
        For arrays that are not 3D/4D, an overlay of another shape, bad limits, ``alpha``
        outside [0, 1], an unknown ``layout``, bad ``spacing`` or ``index``.

    Examples
    --------
    The three planes of a volume, with an overlay where its values exceed 0.5 (the standard engine
    returns the picture; ``engine="view"``, the default, opens the interactive panel):

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 40)
    >>> g = np.meshgrid(x, x, x, indexing="ij")
    >>> vol = g[0] + g[1] + g[2]
    >>> blob = np.exp(-(g[0]**2 + g[1]**2 + g[2]**2))
    >>> img = misc3d.slices3d(vol, blob, rlim2=(0.5, np.inf), engine="standard")
    >>> img.to_numpy().ndim
    3
    """
    if vol is not None:
        if vol1 is not None:
            raise TypeError("slices3d: give vol1 or vol (the seed's name), not both")
        vol1 = vol
    if vol1 is None:
        raise TypeError("slices3d: missing the volume vol1")
    if col is not None:
        if col1 is not None:
            raise TypeError("slices3d: give col1 or col (the seed's name), not both")
        col1 = col
    eng = _engines.normalize_engine(engine)
    if eng == "none":
        raise ValueError('engine: slices3d draws; use "view", "standard" or "notebook"')
    if is_dataarray(vol1) and spacing is None and np.ndim(vol1) == 3:
        # the coordinates set the voxel size (slices3d's spacing takes three grids)
        vol1, gx, gy, gz = _labelled(vol1, None, None, None, "vol1")
        spacing = [1.0 if g is None else g for g in (gx, gy, gz)]
    vol1, _, _, _ = _labelled(vol1, None, None, None, "vol1")
    if vol2 is not None:
        vol2, _, _, _ = _labelled(vol2, None, None, None, "vol2")
    a1 = _volume(vol1, "vol1", (3, 4))
    a2 = None if vol2 is None else _volume(vol2, "vol2", (3, 4))
    if a2 is not None and (
        a2.shape[:3] != a1.shape[:3] or (a2.ndim == 4 and a2.shape[3] != (a1.shape + (1,))[3])
    ):
        raise ValueError(
            f"vol2: must have vol1's shape {a1.shape} (or its first three dims), got {a2.shape}"
        )
    alpha = float(alpha)
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha: must lie in [0, 1], got {alpha}")
    scale = float(scale)
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale: must be a positive number, got {scale}")
    lim1 = _native.volume_limits(a1, _limits(rlim1, "rlim1"), "rlim1")
    c1 = palette_colors(gray_colors(512) if col1 is None else col1, "col1")
    lim2 = c2 = None
    if a2 is not None:
        lim2 = _native.volume_limits(
            a2, _limits((-math.inf, math.inf) if rlim2 is None else rlim2, "rlim2"), "rlim2"
        )
        c2 = palette_colors(heat_colors(256) if col2 is None else col2, "col2")
    sp = _spacing(spacing, a1.shape)
    idx = _index(index, a1.shape)
    w = int(round(800 * scale)) if width is None else int(width)
    if not 1 <= w <= 16384:
        # (as draw_scene's sides: a picture 2**31 pixels wide cannot be allocated)
        arg = "scale" if width is None else "width"
        raise ValueError(f"{arg}: the picture's width must lie in [1, 16384], got {w}")
    bgc = [float(t) for t in to_rgba(bg, "bg")[0]]
    opts = {
        "col1": c1,
        "rlim1": lim1,
        "col2": c2,
        "rlim2": lim2,
        "alpha": alpha,
        "cross": bool(cross),
        "main": "" if main is None else str(main),
        "bg": bgc,
        "spacing": sp,
        "layout": str(layout),
        "width": w,
    }
    return _engines.render_slices(a1, a2, idx, opts, engine)


@_engines.provides("slices", "standard")
def _slices_picture(
    a1: NDArray[Any], a2: NDArray[Any] | None, idx: list[int], opts: dict[str, Any]
) -> Image:
    """slices3d's picture, drawn by the core (the standard engine)."""
    rgba, _ = _native.slices3d_render(
        a1, a2, opts["col1"], opts["rlim1"], opts["col2"], opts["rlim2"], opts["alpha"],
        opts["cross"], opts["main"], opts["bg"], opts["spacing"], opts["layout"],
        opts["width"], idx,
    )  # fmt: skip
    return Image(rgba, None)
