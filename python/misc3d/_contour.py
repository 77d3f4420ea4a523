"""Isosurfaces: :func:`contour3d` and :func:`compute_contour3d` (marching cubes 33).

The kernel (``misc3d-core``) reads the volume in its own dtype and memory order, resolves
every ambiguous face with the asymptotic decider and every ambiguous interior with an exact
test of the trilinear interpolant, and returns an indexed mesh whose vertices (one per cut
grid edge) carry normals from the field's gradient. This module only checks and normalises
arguments.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _dask
from . import _misc3d as _native
from ._engines import normalize_engine, render
from ._triangles import Material, Triangles3D

__all__ = ["contour3d", "compute_contour3d"]

_AXES = ("x", "y", "z")


def _grid(g: ArrayLike | None, n: int, arg: str) -> NDArray[np.float64]:
    """A strictly increasing float64 grid of ``n`` points (default ``0..n-1``)."""
    if g is None:
        return np.arange(n, dtype=np.float64)
    a = np.asarray(g)
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{arg}: expected a 1-D array of numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{arg}: expected a 1-D grid, got shape {a.shape}")
    if len(a) != n:
        raise ValueError(f"{arg}: expected {n} grid points (the volume's extent), got {len(a)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{arg}: grid values must be finite")
    if n > 1 and not np.all(np.diff(a) > 0):
        i = int(np.flatnonzero(np.diff(a) <= 0)[0]) + 1
        raise ValueError(
            f"{arg}: grid must be strictly increasing, but element {i} ({a[i]}) <= "
            f"element {i - 1} ({a[i - 1]})"
        )
    return a


def _call_on_grid(fun: Callable[..., Any], grids: Sequence[NDArray[np.float64]], arg: str) -> NDArray[Any]:
    shape = tuple(len(g) for g in grids)
    xx, yy, zz = np.meshgrid(*grids, indexing="ij")
    out = np.asarray(fun(xx, yy, zz))
    if out.shape != shape:
        try:
            out = np.ascontiguousarray(np.broadcast_to(out, shape))
        except ValueError:
            raise ValueError(
                f"{arg}: the function returned an array of shape {out.shape}; expected {shape} "
                "(one value per grid point, np.meshgrid(x, y, z, indexing='ij'))"
            ) from None
    return out


def _check_volume(vol: Any, arg: str = "f") -> NDArray[Any]:
    """The volume as an ndarray of a dtype the kernel reads in place (no copy for float32/64,
    integer and bool arrays in native byte order, whatever their strides; memmaps stay memmaps)."""
    a = vol if isinstance(vol, np.ndarray) else np.asarray(vol)
    if a.dtype.kind == "c":
        raise TypeError(f"{arg}: complex values cannot be contoured; pass the real part or abs()")
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{arg}: expected an array of real numbers, got dtype {a.dtype}")
    if a.ndim != 3:
        raise ValueError(f"{arg}: expected a 3D array (or a function of x, y, z), got shape {a.shape}")
    if a.dtype.kind == "f" and a.dtype.itemsize not in (4, 8):
        a = a.astype(np.float32 if a.dtype.itemsize < 4 else np.float64)
    if not a.dtype.isnative:
        a = a.astype(a.dtype.newbyteorder("="))
    return a


def _volume_and_grids(
    f: Any, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None
) -> tuple[NDArray[Any], list[NDArray[np.float64]]]:
    if callable(f):
        if x is None or y is None or z is None:
            missing = [n for n, g in zip(_AXES, (x, y, z)) if g is None]
            raise ValueError(f"{', '.join(missing)}: a function f needs the grids x, y and z")
        grids = [_grid(g, len(np.asarray(g)), n) for g, n in zip((x, y, z), _AXES)]
        vol = _check_volume(_call_on_grid(f, grids, "f"))
        return vol, grids
    vol = _check_volume(f)
    grids = [_grid(g, n, name) for g, n, name in zip((x, y, z), vol.shape, _AXES)]
    return vol, grids


def _one_mask(m: Any, shape: tuple[int, ...], grids: Sequence[NDArray[np.float64]]) -> NDArray[np.bool_] | None:
    if m is None:
        return None
    if callable(m):
        m = _call_on_grid(m, grids, "mask")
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
        lv = np.atleast_1d(np.asarray(level, dtype=np.float64)).ravel()
    except (TypeError, ValueError):
        raise TypeError(f"level: expected numbers, got {level!r}") from None
    if lv.size == 0:
        raise ValueError("level: expected at least one level")
    if np.isnan(lv).any():
        raise ValueError("level: levels must be numbers, got NaN")
    return lv


def contour3d(
    f: Any,
    level: Any,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: Any = None,
    color: Any = "white",
    color2: Any = None,
    alpha: Any = 1,
    fill: Any = True,
    col_mesh: Any = None,
    material: Any = "default",
    smooth: Any = 0,
    add: Any = False,
    draw: bool = True,
    engine: str = "view",
    separate: bool = False,
    out: Any = None,
    compute: bool = True,
    **render_args: Any,
) -> Any:
    """Isosurfaces of a function or 3D array (marching cubes 33), as in misc3d.

    Parameters
    ----------
    f : ndarray of shape (nx, ny, nz), or callable
        The volume (any real dtype: float32/64, integers, bool; C or Fortran order, any
        strides, numpy memmaps; read in place without a copy), axis 0 along ``x``. Or a
        vectorised function ``f(x, y, z)``, called once with the three ``(nx, ny, nz)`` arrays
        of ``np.meshgrid(x, y, z, indexing="ij")``. Or a ``dask.array.Array`` or
        ``zarr.Array`` (needs ``misc3d[dask]``): contoured block by block on Dask's active
        scheduler, giving the in-memory mesh (see ``out`` and ``compute``).
    level : float or sequence of float
        The levels. A level outside the data's range gives a mesh with no triangles.
    x, y, z : array_like, optional
        Strictly increasing grids (uneven spacing allowed), ``0..n-1`` by default (misc3d's
        default is ``1..n``). Required with a function ``f``.
    mask : ndarray of bool, callable, or list of those, optional
        Only cells whose eight corners are ``True`` are contoured; a list gives one mask per
        level (recycled).
    color, color2, alpha, fill, col_mesh, material, smooth
        Properties of the meshes (see :class:`Triangles3D`), each recycled over the levels, so
        every level gets its own (misc3d used the first material and smooth for all).
        Colours may be functions of the triangle midpoints ``color(x, y, z)``.
    add : bool or Image
        Passed to the engine (draw over the current picture or into the open viewer).
    draw : bool
        ``False`` returns the meshes without drawing (like ``engine="none"``).
    engine : {"view", "rgl", "standard", "grid", "none"}
        Where to draw.
    separate : bool
        Split each level into its connected components; returns one flat list of meshes.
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
        Passed to the engine (e.g. :func:`draw_scene` arguments).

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
    """
    eng = normalize_engine(engine)
    lv = _levels(level)
    chunked = _dask.is_chunked(f) or out is not None
    if chunked:
        vol, grids = _chunked_volume_and_grids(f, x, y, z)
    else:
        vol, grids = _volume_and_grids(f, x, y, z)
    nlev = len(lv)
    masks = _dask.chunked_masks(mask, nlev, vol) if chunked else _masks(mask, nlev, vol.shape, grids)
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
        return render(chunked_scene, engine, add, **render_args)
    meshes: list[Triangles3D] = []
    for i, lev in enumerate(lv):
        v, n, fc = _native.contour3d_mesh(vol, float(lev), *grids, masks[i])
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
    scene: Any = meshes[0] if (nlev == 1 and not separate) else meshes
    if not draw or eng == "none":
        return scene
    return render(scene, engine, add, **render_args)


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
    vol: Any,
    maxvol: float | None = None,
    level: float | None = None,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    mask: Any = None,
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
    """
    if level is None:
        raise ValueError("level: required")
    lv = _levels(level)
    if len(lv) != 1:
        raise ValueError(f"level: compute_contour3d takes one level, got {len(lv)}")
    if maxvol is not None and not np.isfinite(float(maxvol)):
        raise ValueError(f"maxvol: expected a finite number, got {maxvol!r}")
    if _dask.is_chunked(vol):
        dv, grids = _chunked_volume_and_grids(vol, x, y, z)
        ((v, _, fc),) = _dask.contour_chunked(dv, lv, grids, _dask.chunked_masks(mask, 1, dv))
        return np.ascontiguousarray(v[fc].reshape(-1, 3), dtype=np.float64)
    vol_, grids = _volume_and_grids(_check_volume(vol, "vol"), x, y, z)
    m = _masks(mask, 1, vol_.shape, grids)[0]
    v, _, fc = _native.contour3d_mesh(vol_, float(lv[0]), *grids, m)
    return np.ascontiguousarray(v[fc].reshape(-1, 3), dtype=np.float64)
