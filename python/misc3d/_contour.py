"""Isosurfaces: :func:`contour3d` and :func:`compute_contour3d` (marching cubes 33).

The kernel (``misc3d-core``) reads the volume in its own dtype and memory order, resolves
every ambiguous face with the asymptotic decider and every ambiguous interior with an exact
test of the trilinear interpolant, and returns an indexed mesh whose vertices (one per cut
grid edge) carry normals from the field's gradient. This module only checks and normalises
arguments.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, Union, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _dask
from . import _misc3d as _native
from ._checks import call_on_grid, grid, volume
from ._colors import ColorArg, colormap, colormap_colors
from ._engines import check_render_args, normalize_engine, render
from ._interop import from_dataarray, is_dataarray, split_masked
from ._limits import check_contour
from ._progress import progress_enabled, reporting
from ._scene import Material, MaterialSpec, Triangles3D

if TYPE_CHECKING:
    from ._image import Image
    from .view import Viewer

#: ``level``: one number or several.
LevelSpec = Union[float, Sequence[float], NDArray[Any]]

#: ``f``: a 3-D array (numpy, masked, xarray) or a vectorised function of ``x, y, z``.
VolumeSpec = Union[ArrayLike, Callable[..., ArrayLike]]

#: ``mask``: booleans of the volume's shape, a function of ``x, y, z``, or one per level.
MaskSpec = Union[ArrayLike, Callable[..., ArrayLike], Sequence[Any], None]

__all__ = ["contour3d", "compute_contour3d"]

_AXES = ("x", "y", "z")


def _grid(g: ArrayLike | None, n: int, arg: str) -> NDArray[np.float64]:
    """A strictly increasing float64 grid of ``n`` points (default ``0..n-1``)."""
    return grid(g, n, arg)


def _check_volume(vol: Any, arg: str = "f") -> NDArray[Any]:
    """The volume as an ndarray of a dtype the kernel reads in place (no copy for float32/64,
    integer and bool arrays in native byte order, whatever their strides; memmaps stay memmaps)."""
    return volume(vol, arg, (3,), hint=" (or a function of x, y, z)")


def _volume_and_grids(
    f: Any, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None
) -> tuple[NDArray[Any], list[NDArray[np.float64]]]:
    vol, grids, _ = _volume_grids_mask(f, x, y, z)
    return vol, grids


def _volume_grids_mask(
    f: Any, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None, arg: str = "f"
) -> tuple[NDArray[Any], list[NDArray[np.float64]], NDArray[np.bool_] | None]:
    """The volume, its grids and the validity mask of a ``numpy.ma.MaskedArray`` volume
    (``True`` where not masked; ``None`` for other volumes). An ``xarray.DataArray`` gives its
    coordinates as the grids not given."""
    if is_dataarray(f):
        f, x, y, z = from_dataarray(f, x, y, z, arg)
    if not callable(f):
        data, valid = split_masked(f)
        vol = _check_volume(data, arg)
        grids = [_grid(g, n, name) for g, n, name in zip((x, y, z), vol.shape, _AXES)]
        return vol, grids, valid
    vol, grids = _function_volume(f, x, y, z)
    return vol, grids, None


def _function_volume(
    f: Callable[..., Any], x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None
) -> tuple[NDArray[Any], list[NDArray[np.float64]]]:
    if callable(f):
        if x is None or y is None or z is None:
            missing = [n for n, g in zip(_AXES, (x, y, z)) if g is None]
            raise ValueError(f"{', '.join(missing)}: a function f needs the grids x, y and z")
        grids = [_grid(g, len(np.asarray(g)), n) for g, n in zip((x, y, z), _AXES)]
        vol = _check_volume(call_on_grid(f, grids, "f"))
        return vol, grids
    vol = _check_volume(f)
    grids = [_grid(g, n, name) for g, n, name in zip((x, y, z), vol.shape, _AXES)]
    return vol, grids


def _one_mask(m: Any, shape: tuple[int, ...], grids: Sequence[NDArray[np.float64]]) -> NDArray[np.bool_] | None:
    if m is None:
        return None
    if callable(m):
        m = call_on_grid(m, grids, "mask")
    a = np.asarray(m)
    if a.dtype.kind not in "biuf":
        raise TypeError(f"mask: expected booleans, got dtype {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"mask: expected shape {shape} (the volume's), got {a.shape}")
    return a if a.dtype == np.bool_ else a.astype(bool)


def _masks(mask: Any, nlev: int, shape: tuple[int, ...], grids: Sequence[NDArray[np.float64]]) -> list[NDArray[np.bool_] | None]:
    per_level = isinstance(mask, (list, tuple)) and all(
        m is None or callable(m) or (isinstance(m, np.ndarray) and m.ndim == 3) for m in mask
    )
    if per_level and len(mask) > 0:
        done = [_one_mask(m, shape, grids) for m in mask]
        return [done[i % len(done)] for i in range(nlev)]
    one = _one_mask(mask, shape, grids)
    return [one] * nlev


def _is_single_color(c: Any) -> bool:
    if c is None or isinstance(c, str) or callable(c):
        return True
    if isinstance(c, tuple) and len(c) in (3, 4) and all(isinstance(v, (int, float, np.number)) for v in c):
        return True
    return isinstance(c, np.ndarray) and c.ndim == 1 and c.dtype.kind in "fiu" and len(c) in (3, 4)


def _recycle(value: Any, n: int, arg: str, single: Callable[[Any], bool]) -> list[Any]:
    """One value per level: a single value is repeated, a sequence is recycled (misc3d)."""
    if single(value):
        return [value] * n
    seq = list(value)
    if not seq:
        raise ValueError(f"{arg}: expected at least one value")
    return [seq[i % len(seq)] for i in range(n)]


def _is_scalar(v: Any) -> bool:
    return np.ndim(v) == 0


def _is_material(v: Any) -> bool:
    return isinstance(v, (str, Material, Mapping))


def _fast_mesh(
    vertices: NDArray[np.float32],
    normals: NDArray[np.float32],
    faces: NDArray[np.int32],
    props: Mapping[str, Any],
) -> Triangles3D:
    """A Triangles3D from the kernel's output, which needs no validation (finite vertices,
    in-range indices by construction): skips two passes over large meshes."""
    return Triangles3D._trusted(vertices, faces, normals, **props)


def _split_components(
    v: NDArray[np.float32], n: NDArray[np.float32], f: NDArray[np.int32]
) -> list[tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.int32]]]:
    if len(f) == 0:
        return []
    labels, count = _native.mesh_components(f, len(v))
    labels = np.asarray(labels, dtype=np.intp)
    order = np.argsort(labels, kind="stable")
    splits = np.cumsum(np.bincount(labels, minlength=count))[:-1]
    out = []
    for fi in np.split(f[order], splits):
        used, inv = np.unique(fi, return_inverse=True)
        sub = np.ascontiguousarray(inv.reshape(-1, 3), dtype=np.int32)
        out.append((np.ascontiguousarray(v[used]), np.ascontiguousarray(n[used]), sub))
    return out


def _levels(level: Any) -> NDArray[np.float64]:
    if level is None:
        raise ValueError("level: required (one number or several)")
    try:
        kind = np.asarray(level).dtype.kind
    except (TypeError, ValueError):
        kind = "O"
    if isinstance(level, (str, bytes)) or kind in "USOb":
        raise TypeError(f"level: expected a number or a sequence of numbers, got {level!r}")
    try:
        lv = np.atleast_1d(np.asarray(level, dtype=np.float64)).ravel()
    except (TypeError, ValueError):
        raise TypeError(f"level: expected numbers, got {level!r}") from None
    if lv.size == 0:
        raise ValueError("level: expected at least one level")
    if np.isnan(lv).any():
        raise ValueError("level: levels must be numbers, got NaN")
    return lv


@overload
def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    *,
    draw: bool = True,
    engine: Literal["none"],
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Triangles3D | list[Triangles3D]: ...


@overload
def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    *,
    draw: Literal[False],
    engine: str = ...,
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Triangles3D | list[Triangles3D]: ...


@overload
def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    *,
    draw: Literal[True] = True,
    engine: Literal["standard", "grid"],
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Image: ...


@overload
def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    draw: Literal[True] = True,
    engine: Literal["view", "rgl"] = "view",
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Viewer: ...


@overload
def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    draw: bool = True,
    engine: str = "view",
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Triangles3D | list[Triangles3D] | Image | Viewer: ...


def contour3d(
    f: VolumeSpec,
    level: LevelSpec,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
    color: ColorArg | Sequence[ColorArg] = "white",
    color2: ColorArg | Sequence[ColorArg] | None = None,
    alpha: float | Sequence[float] = 1,
    fill: bool | Sequence[bool] = True,
    col_mesh: ColorArg | Sequence[ColorArg] | None = None,
    material: MaterialSpec | Sequence[MaterialSpec] = "default",
    smooth: int | Sequence[int] = 0,
    add: bool | Image | Viewer = False,
    draw: bool = True,
    engine: str = "view",
    separate: bool = False,
    progress: bool | None = None,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Triangles3D | list[Triangles3D] | Image | Viewer:
    """Isosurfaces of a function or 3D array (marching cubes 33), as in misc3d.

    Parameters
    ----------
    f : ndarray of shape (nx, ny, nz), or callable
        The volume (any real dtype: float32/64, integers, bool; C or Fortran order, any
        strides, numpy memmaps; read in place without a copy), axis 0 along ``x``. Or a
        vectorised function ``f(x, y, z)``, called once with the three ``(nx, ny, nz)`` arrays
        of ``np.meshgrid(x, y, z, indexing="ij")``. A ``numpy.ma.MaskedArray`` contours
        only the cells whose eight corners are unmasked (its mask combines with ``mask``). An
        ``xarray.DataArray`` gives its coordinates as ``x``, ``y`` and ``z`` (in the order of
        its dimensions; a decreasing coordinate is flipped) unless they are given.
        Or a ``dask.array.Array`` or ``zarr.Array`` (needs ``misc3d[dask]``): contoured block
        by block on Dask's active scheduler, giving the in-memory mesh (see ``out`` and
        ``compute``).
    level : float or sequence of float
        The levels (numbers; strings are refused). A level outside the data's range gives a
        mesh with no triangles.
    x, y, z : array_like, optional
        Strictly increasing grids (uneven spacing allowed), ``0..n-1`` by default (misc3d's
        default is ``1..n``). Required with a function ``f``.
    mask : ndarray of bool, callable, or list of those, optional
        Only cells whose eight corners are ``True`` are contoured; a list gives one mask per
        level (recycled).
    color, color2, alpha, fill, col_mesh, material, smooth
        Properties of the meshes (see :class:`Triangles3D`), each recycled over the levels, so
        every level gets its own (misc3d used the first material and smooth for all).
        Colours may be functions of the triangle midpoints ``color(x, y, z)`` (three ``(N,)``
        arrays; one colour or ``N`` back). A colour map (a matplotlib ``Colormap`` such as
        ``plt.cm.viridis``, its name ``"viridis"``, or a palette function such as
        :func:`heat_colors`) as ``color`` colours each level by its value over several levels
        (lowest to highest, as matplotlib's ``contour`` does), and the triangles of a single
        level by the ``z`` of their midpoints.
    add : bool or Image
        Passed to the engine (draw over the current picture or into the open viewer).
    draw : bool
        ``False`` returns the meshes without drawing (like ``engine="none"``).
    engine : {"view", "rgl", "standard", "grid", "none"}
        Where to draw.
    separate : bool
        Split each level into its connected components; returns one flat list of meshes.
    progress : bool, optional
        Show a progress bar (``tqdm`` where installed, else ``logging``) for contouring and
        drawing that runs longer than 2 s; ``None`` (the default) shows it in interactive
        sessions (a prompt, IPython, Jupyter). Ctrl-C stops long work in any case.
    out : str or os.PathLike, optional
        Write the meshes to this zarr store (a directory such as ``"mesh.zarr"``, overwritten)
        from the Dask workers, without gathering them, and return them opened lazily
        (:func:`open_mesh`); nothing is drawn and the store holds geometry only. With a numpy
        ``f``, the volume is first wrapped with ``dask.array.from_array``. See the Dask page of
        the docs for the store's layout.
    compute : bool
        For a chunked ``f`` (``dask.array.Array`` or ``zarr.Array``): ``False`` returns a
        ``dask.delayed.Delayed`` of what ``draw=False`` returns, without computing (and
        without drawing), as ``dask.array.to_zarr(..., compute=False)`` does. Not with ``out``.
    **render_args
        Passed to the engine: :func:`draw_scene`'s arguments (and ``bbox`` for the viewer).
        An unknown keyword raises a ``TypeError`` that suggests the nearest valid name, also
        with ``engine="none"``.

    Returns
    -------
    Triangles3D or list of Triangles3D
        For ``engine="none"`` or ``draw=False``: one mesh per level (a list for several
        levels or ``separate=True``). Vertices and normals are float32 ``(V, 3)`` (one vertex
        per cut grid edge, shared), faces int32 ``(N, 3)``; normals are unit gradients of
        ``-f`` and triangles are wound so that ``(v2 - v1) × (v3 - v2)`` points toward
        decreasing ``f`` (misc3d's convention). Otherwise what the engine returns.

    Notes
    -----
    The surface has the topology of the trilinear interpolant (MC33): away from the grid's
    walls, masks and NaN cells, every edge is shared by exactly two consistently wound
    triangles. Ties: a value equal to the level counts as below it (``value > level`` is
    inside), also on face and interior saddles. Unlike misc3d, a level equal to the maximum
    therefore gives no triangles (misc3d switches to ``>=`` there and returns degenerate
    triangles at the maximum). Cells with a NaN corner are skipped.

    Memory: besides the output, the kernel needs three planes of the volume's sign codes per
    thread and each thread's part of the mesh while it is made. A mesh of up to 4 MiB is
    gathered from those parts at the end; a larger one is appended to its own arrays as it is
    made, so that only a few parts are held at a time. The per-thread buffers are kept for
    the next call, up to 96 MiB (more of them for 5 seconds). The arrays of a larger mesh
    (1 MiB or more each) are handed to numpy without a copy; once numpy frees them, they are
    kept for 5 seconds for the next large mesh: at most 1 GiB in all (a sixteenth of the
    machine's memory where that is less), and the kernel may take those of 64 MiB or more
    back at once under memory pressure. Repeated contouring (a level slider, the frames of a
    4D array) then writes into memory that is already mapped instead of paying for fresh
    pages.

    Examples
    --------
    The seed's ball: the level surface ``x^2 + y^2 + z^2 = 4``, a sphere of radius 2.

    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 20)
    >>> ball = misc3d.contour3d(lambda x, y, z: x**2 + y**2 + z**2, 4, x, x, x, engine="none")
    >>> len(ball), round(ball.area(), 2)
    (3308, 50.03)

    Several levels give one mesh each, with their own colours and opacities:

    >>> v = np.add.outer(np.add.outer(x**2, x**2), x**2)
    >>> shells = misc3d.contour3d(v, [1, 2, 3], x, x, x, color=["red", "green", "blue"],
    ...                           alpha=[0.3, 0.5, 1], engine="none")
    >>> [len(s) > 0 for s in shells]
    [True, True, True]

    A picture with the software renderer (``engine="view"``, the default, opens a window):

    >>> img = misc3d.contour3d(v, 3, x, x, x, engine="standard", width=200, height=200)
    >>> img.to_numpy().shape
    (200, 200, 4)
    """
    eng = normalize_engine(engine)
    check_render_args(contour3d, render_args, engine)
    lv = _levels(level)
    chunked = _dask.is_chunked(f) or out is not None
    valid = None
    if chunked:
        vol, grids = _chunked_volume_and_grids(f, x, y, z)
    else:
        vol, grids, valid = _volume_grids_mask(f, x, y, z)
    nlev = len(lv)
    if chunked:
        masks = _dask.chunked_masks(mask, nlev, vol)
    else:
        check_contour(vol, lv)
        masks = _masks(mask, nlev, vol.shape, grids)
        if valid is not None:
            masks = [valid if m is None else (m & valid) for m in masks]
    cmap = colormap(color)
    if cmap is not None and nlev > 1:
        # a colour map over several levels colours each level by its value
        color = list(colormap_colors(cmap, lv))
    colors = _recycle(color, nlev, "color", _is_single_color)
    colors2 = _recycle(color2, nlev, "color2", _is_single_color)
    cmesh = _recycle(col_mesh, nlev, "col_mesh", _is_single_color)
    alphas = _recycle(alpha, nlev, "alpha", _is_scalar)
    fills = _recycle(fill, nlev, "fill", _is_scalar)
    mats = _recycle(material, nlev, "material", _is_material)
    smooths = _recycle(smooth, nlev, "smooth", _is_scalar)
    props_of = [
        {
            "color": colors[i],
            "color2": colors2[i],
            "alpha": alphas[i],
            "fill": fills[i],
            "col_mesh": cmesh[i],
            "smooth": smooths[i],
            "material": mats[i],
        }
        for i in range(nlev)
    ]
    if chunked:
        if out is not None:
            if separate:
                raise ValueError("separate: not with out= (split the stored mesh after loading it)")
            return _dask.contour_chunked(vol, lv, grids, masks, out=out, compute=compute)
        if not compute:
            import dask

            arrays = _dask.contour_chunked(vol, lv, grids, masks, compute=False)
            return dask.delayed(_scene_of, pure=True)(arrays, props_of, separate)
        chunked_scene = _scene_of(_dask.contour_chunked(vol, lv, grids, masks), props_of, separate)
        if not draw or eng == "none":
            return chunked_scene
        return render(chunked_scene, engine, add, **render_args)  # type: ignore[return-value]
    meshes: list[Triangles3D] = []
    show = progress_enabled(progress)
    for i, lev in enumerate(lv):
        with reporting(show):
            v, n, fc = _native.contour3d_mesh(vol, float(lev), grids[0], grids[1], grids[2], masks[i])
        props = {
            "color": colors[i],
            "color2": colors2[i],
            "alpha": alphas[i],
            "fill": fills[i],
            "col_mesh": cmesh[i],
            "smooth": smooths[i],
            "material": mats[i],
        }
        if separate:
            meshes.extend(_fast_mesh(a, b, c, props) for a, b, c in _split_components(v, n, fc))
        else:
            meshes.append(_fast_mesh(v, n, fc, props))
    scene: Triangles3D | list[Triangles3D] = meshes[0] if (nlev == 1 and not separate) else meshes
    if not draw or eng == "none":
        return scene
    with reporting(show):
        return render(scene, engine, add, **render_args)  # type: ignore[return-value]


def _chunked_volume_and_grids(
    f: Any, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None
) -> tuple[Any, list[NDArray[np.float64]]]:
    """A chunked (or, for ``out=``, wrapped) volume as a dask array, and its grids."""
    if callable(f):
        raise TypeError("f: out= takes an array (numpy, dask or zarr), not a function")
    if _dask.is_chunked(f):
        vol = _dask.chunked_volume(f)
    else:
        import dask.array as da

        vol = _dask.chunked_volume(da.from_array(_check_volume(f)))
    grids = [_grid(g, int(n), name) for g, n, name in zip((x, y, z), vol.shape, _AXES)]
    return vol, grids


def _scene_of(arrays: list[tuple[Any, Any, Any]], props_of: list[dict[str, Any]], separate: bool) -> Any:
    """The meshes of the levels' arrays, as contour3d returns them."""
    meshes: list[Triangles3D] = []
    for (v, n, fc), props in zip(arrays, props_of):
        if separate:
            meshes.extend(_fast_mesh(a, b, c, props) for a, b, c in _split_components(v, n, fc))
        else:
            meshes.append(_fast_mesh(v, n, fc, props))
    return meshes[0] if (len(arrays) == 1 and not separate) else meshes


def compute_contour3d(
    vol: ArrayLike,
    maxvol: float | None = None,
    level: float | None = None,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: MaskSpec = None,
) -> NDArray[np.float64]:
    """The raw triangles of one level of a 3D array (misc3d's ``computeContour3d``).

    Parameters
    ----------
    vol : ndarray of shape (nx, ny, nz)
        The volume (any real dtype and layout, read in place).
    maxvol : float, optional
        Accepted for misc3d's argument order; misc3d uses it only to switch to ``>=`` when
        ``level == maxvol``, which this implementation does not do (see :func:`contour3d`).
    level : float
        The level (required).
    x, y, z : array_like, optional
        Strictly increasing grids, ``0..n-1`` by default.
    mask : ndarray of bool or callable, optional
        Only cells whose eight corners are ``True`` are contoured.

    Returns
    -------
    ndarray of shape (3N, 3), float64
        The triangles' corners, rows in threes, wound toward decreasing values.

    Notes
    -----
    ``vol`` may be a ``dask.array.Array`` or a ``zarr.Array``: it is then contoured block by
    block on Dask's active scheduler, as :func:`contour3d` does, with the same triangles.

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 20)
    >>> vol = np.add.outer(np.add.outer(x**2, x**2), x**2)
    >>> corners = misc3d.compute_contour3d(vol, level=4, x=x, y=x, z=x)
    >>> corners.shape
    (9924, 3)
    >>> bool(np.allclose(np.linalg.norm(corners, axis=1), 2, atol=0.05))
    True
    """
    if level is None:
        raise ValueError("level: required")
    lv = _levels(level)
    if len(lv) != 1:
        raise ValueError(f"level: compute_contour3d takes one level, got {len(lv)}")
    if maxvol is not None and not np.isfinite(float(maxvol)):
        raise ValueError(f"maxvol: expected a finite number, got {maxvol!r}")
    if callable(vol):
        raise TypeError("vol: expected a 3D array (compute_contour3d takes no function)")
    if _dask.is_chunked(vol):
        dv, grids = _chunked_volume_and_grids(vol, x, y, z)
        ((v, _, fc),) = _dask.contour_chunked(dv, lv, grids, _dask.chunked_masks(mask, 1, dv))
        return np.ascontiguousarray(v[fc].reshape(-1, 3), dtype=np.float64)
    vol_, grids, valid = _volume_grids_mask(vol, x, y, z, "vol")
    check_contour(vol_, lv, per_vertex=144)
    m = _masks(mask, 1, vol_.shape, grids)[0]
    if valid is not None:
        m = valid if m is None else (m & valid)
    v, _, fc = _native.contour3d_mesh(vol_, float(lv[0]), grids[0], grids[1], grids[2], m)
    return np.ascontiguousarray(v[fc].reshape(-1, 3), dtype=np.float64)
