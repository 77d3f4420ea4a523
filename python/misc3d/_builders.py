"""Mesh builders over grids: ``surface_triangles`` and ``parametric3d``."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._checks import user_stacklevel
from ._colors import ColorArg
from ._engines import check_render_args, normalize_engine, render
from ._limits import check_output
from ._scene import MaterialSpec, Triangles3D

if TYPE_CHECKING:
    from ._image import Image
    from .view import Viewer

__all__ = ["surface_triangles", "parametric3d", "eval_callable", "as_grid_vector"]

#: Bytes per grid point of a grid mesh while it is made: the coordinate grids, the function
#: values, the vertex array and two triangles (with room for the functions' temporaries).
_GRID_POINT_BYTES = 160


def _check_grid_size(nu: int, nv: int, arg: str) -> None:
    check_output(arg, float(_GRID_POINT_BYTES) * nu * nv, f"a {nu} x {nv} grid mesh")


def as_grid_vector(a: ArrayLike, arg: str, min_len: int = 2) -> NDArray[np.float64]:
    """A 1-D float64 grid vector of at least ``min_len`` finite values.

    Raises
    ------
    ValueError
        When ``a`` is not 1-D, too short or not finite.
    """
    v = np.asarray(a, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"{arg}: expected a 1-D vector, got shape {v.shape}")
    if len(v) < min_len:
        raise ValueError(f"{arg}: expected at least {min_len} values, got {len(v)}")
    if not np.isfinite(v).all():
        raise ValueError(f"{arg}: values must be finite")
    return v


def eval_callable(
    f: Callable[..., Any], grids: tuple[NDArray[np.float64], ...], arg: str
) -> NDArray[np.float64]:
    """Calls a vectorised ``f(*grids)`` once and checks that it returns the grids' shape
    (or something broadcastable to it).

    Raises
    ------
    ValueError
        When the result cannot be broadcast to the grid shape; the message says what came back.
    """
    shape = grids[0].shape
    out = np.asarray(f(*grids))
    if out.dtype.kind not in "fiub":
        raise TypeError(f"{arg}: the function must return numbers, got dtype {out.dtype}")
    try:
        return np.broadcast_to(out.astype(np.float64, copy=False), shape)
    except ValueError:
        raise ValueError(
            f"{arg}: the function returned an array of shape {out.shape}; expected {shape} "
            "(it is called once with grid arrays and must be vectorised)"
        ) from None


def _grid_triangles(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    z: NDArray[np.float64],
    who: str,
    props: dict[str, Any],
) -> Triangles3D:
    nx, ny = x.shape
    # expand.grid order: i (first axis) fastest.
    pts = np.stack([x.ravel(order="F"), y.ravel(order="F"), z.ravel(order="F")], axis=1)
    verts, faces, dropped = _native.grid_mesh(np.ascontiguousarray(pts), nx, ny)
    if dropped:
        warnings.warn(
            f"{who}: dropped {dropped} of {2 * (nx - 1) * (ny - 1)} triangles that touch "
            "NaN or infinite values",
            RuntimeWarning,
            stacklevel=user_stacklevel(),
        )
    return Triangles3D(verts, faces, **props)


def surface_triangles(
    x: ArrayLike,
    y: ArrayLike,
    f: ArrayLike | Callable[..., ArrayLike],
    color: ColorArg = "red",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
) -> Triangles3D:
    """Triangle mesh of the surface ``z = f(x, y)`` over a rectangular grid.

    Parameters
    ----------
    x, y : (nx,) and (ny,) array_like
        Grid coordinates.
    f : (nx, ny) array_like or callable
        Heights, or a vectorised ``f(x, y)`` called once with ``(nx, ny)`` grids.
    color, color2, alpha, fill, col_mesh, smooth, material
        Mesh properties, see :func:`make_triangles`.

    Returns
    -------
    Triangles3D
        ``2 (nx - 1)(ny - 1)`` triangles in misc3d's order; triangles touching a NaN height
        are dropped with a ``RuntimeWarning`` saying how many.

    Examples
    --------
    misc3d's paraboloid (``drawScene(surfaceTriangles(...))``):

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-1, 1, 30)
    >>> s = misc3d.surface_triangles(x, x, lambda x, y: x**2 + y**2, color2="green")
    >>> len(s), len(s.vertices), round(s.area(), 6)
    (1682, 900, 7.443705)

    A height matrix, as for R's ``volcano``:

    >>> z = 2 * misc3d.datasets.volcano()
    >>> vtri = misc3d.surface_triangles(10 * np.arange(1, 88), 10 * np.arange(1, 62), z,
    ...                                 color="green3")
    >>> img = misc3d.draw_scene(vtri, screen={"x": 40, "y": -40, "z": -135}, scale=False,
    ...                         width=200, height=200)
    >>> img.width, img.height
    (200, 200)
    """
    xv = as_grid_vector(x, "x")
    yv = as_grid_vector(y, "y")
    _check_grid_size(len(xv), len(yv), "x, y")
    gx, gy = np.meshgrid(xv, yv, indexing="ij")
    if callable(f):
        z = eval_callable(f, (gx, gy), "f")
    else:
        z = np.asarray(f, dtype=np.float64)
        if z.shape != gx.shape:
            raise ValueError(f"f: expected a matrix of shape {gx.shape} (len(x), len(y)), got {z.shape}")
    props: dict[str, Any] = dict(
        color=color, color2=color2, alpha=alpha, fill=fill, col_mesh=col_mesh,
        smooth=smooth, material=material,
    )
    return _grid_triangles(gx, gy, z, "surface_triangles", props)


def _param_vector(
    vec: ArrayLike | None, lo: float | None, hi: float | None, n: int, name: str
) -> NDArray[np.float64]:
    if vec is not None:
        return as_grid_vector(vec, name)
    if lo is None or hi is None:
        raise ValueError(f"{name}: give {name} or both {name}min and {name}max")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n: expected an integer >= 2, got {n!r}")
    for nm, val in ((f"{name}min", lo), (f"{name}max", hi)):
        if not np.isfinite(val):
            raise ValueError(f"{nm}: must be finite, got {val}")
    return np.linspace(float(lo), float(hi), int(n))


@overload
def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    *,
    draw: bool = True,
    engine: Literal["none"],
    **render_args: Any,
) -> Triangles3D: ...


@overload
def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    *,
    draw: Literal[False],
    engine: str = ...,
    **render_args: Any,
) -> Triangles3D: ...


@overload
def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    *,
    draw: Literal[True] = True,
    engine: Literal["standard", "grid"],
    **render_args: Any,
) -> Image: ...


@overload
def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    draw: Literal[True] = True,
    engine: Literal["view", "rgl"] = "view",
    **render_args: Any,
) -> Viewer: ...


@overload
def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    draw: bool = True,
    engine: str = "view",
    **render_args: Any,
) -> Triangles3D | Image | Viewer: ...


def parametric3d(
    fx: Callable[..., ArrayLike],
    fy: Callable[..., ArrayLike],
    fz: Callable[..., ArrayLike],
    u: ArrayLike | None = None,
    v: ArrayLike | None = None,
    umin: float | None = None,
    umax: float | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    n: int = 100,
    color: ColorArg = "white",
    color2: ColorArg | None = None,
    alpha: float | ArrayLike = 1.0,
    fill: bool = True,
    col_mesh: ColorArg | None = None,
    smooth: int = 0,
    material: MaterialSpec = "default",
    add: bool | Image | Viewer = False,
    draw: bool = True,
    engine: str = "view",
    **render_args: Any,
) -> Triangles3D | Image | Viewer:
    """Draw (or build) the two-parameter surface ``(fx(u, v), fy(u, v), fz(u, v))``.

    Parameters
    ----------
    fx, fy, fz : callable
        Vectorised functions called once each with ``(nu, nv)`` grids of ``u`` and ``v``.
    u, v : array_like, optional
        Parameter values; they win over the ranges.
    umin, umax, vmin, vmax : float, optional
        Ranges sampled with ``n`` equally spaced values when ``u``/``v`` are not given.
    n : int
        Number of values per parameter for the ranges.
    color, color2, alpha, fill, col_mesh, smooth, material
        Mesh properties, see :func:`make_triangles`.
    add : bool or Image
        Add to the current picture/window instead of starting a new one.
    draw : bool
        ``False`` returns the mesh without drawing (same as ``engine="none"``).
    engine : {"view", "rgl", "standard", "grid", "none"}
        How to draw.
    **render_args
        Passed on to :func:`draw_scene` (``screen``, ``scale``, ``light``, ...).

    Returns
    -------
    Triangles3D, Image or Viewer
        The mesh for ``engine="none"``/``draw=False``, else what the engine returns. The
        ``u``/``v`` seams are not welded (as in misc3d); triangles touching NaN are dropped
        with a ``RuntimeWarning``.

    Examples
    --------
    A torus, whose area is ``4 pi^2 R r``:

    >>> import numpy as np
    >>> import misc3d
    >>> R, r = 2.0, 0.5
    >>> torus = misc3d.parametric3d(
    ...     lambda u, v: (R + r * np.cos(v)) * np.cos(u),
    ...     lambda u, v: (R + r * np.cos(v)) * np.sin(u),
    ...     lambda u, v: r * np.sin(v),
    ...     umin=0, umax=2 * np.pi, vmin=0, vmax=2 * np.pi, n=100, engine="none")
    >>> len(torus), round(torus.area() / (4 * np.pi**2 * R * r), 3)
    (19602, 0.999)
    """
    eng = normalize_engine(engine)
    check_render_args(parametric3d, render_args, engine)
    for name, fn in (("fx", fx), ("fy", fy), ("fz", fz)):
        if not callable(fn):
            raise TypeError(f"{name}: expected a vectorised function of (u, v)")
    if (u is None or v is None) and isinstance(n, (int, np.integer)) and not isinstance(n, bool):
        # (before the parameter vectors are made: n = 10**9 alone is 8 GB)
        nu = int(n) if u is None else int(np.size(u))
        nv = int(n) if v is None else int(np.size(v))
        _check_grid_size(nu, nv, "n")
    uu = _param_vector(u, umin, umax, n, "u")
    vv = _param_vector(v, vmin, vmax, n, "v")
    _check_grid_size(len(uu), len(vv), "u, v")
    gu, gv = np.meshgrid(uu, vv, indexing="ij")
    xs, ys, zs = (eval_callable(fn, (gu, gv), name) for name, fn in (("fx", fx), ("fy", fy), ("fz", fz)))
    props: dict[str, Any] = dict(
        color=color, color2=color2, alpha=alpha, fill=fill, col_mesh=col_mesh,
        smooth=smooth, material=material,
    )
    tri = _grid_triangles(xs, ys, zs, "parametric3d", props)
    if not draw or eng == "none":
        return tri
    return render(tri, eng, add, **render_args)  # type: ignore[return-value]
