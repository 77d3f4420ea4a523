"""Chunked volumes: :func:`contour3d` of Dask and zarr arrays, block by block on Dask.

Each block of cells (a chunk's) is contoured in two Dask tasks. The first reads the chunk,
contours its interior (the cells whose points and central-difference gradients lie inside the
chunk), cuts the thin pieces of the chunk that the shells of its own and its neighbours'
blocks read (the points up to three deep along each of its faces), and frees the chunk. The second
contours the block's shell (the cells along its faces, in up to six slabs) from those pieces:
the kernel reads exactly the values the in-memory path reads, and no task holds more than one
chunk. The kernel (the in-memory walk, restricted to a window of cells) gives each vertex a
global key (its grid edge, or its cell for MC33's interior vertices); a vertex on an edge that
several windows cut is owned by the window of the first valid cell (in a fixed order) of the
edge's up to four cells, which every window that has the vertex can tell from the points around
it. The kernel returns the window's share: the vertices it owns, in its own order, references
by key to the others, and its seam table (its owned vertices that other windows make too); a
block's windows' shares are joined into one. Vertex ids are then the blocks' offsets plus their
own ranks, and the references are resolved through the owners' seam tables. Every cell belongs
to one window, so no triangle is made twice: the mesh is the in-memory one, vertex for vertex
and bit for bit, up to the order of vertices and faces.

With ``out=``, the workers write the mesh to a zarr group (see :func:`open_mesh`) in two
passes: each block's share to a scratch group, then the final arrays, chunk by chunk, each
chunk by one task, with the references resolved, each scratch part deleted once the chunks that
read it are written; the client gathers only counts.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _misc3d as _native
from ._checks import call_on_grid as _call_on_grid
from ._checks import volume as _check_volume
from ._scene import Triangles3D

__all__ = ["is_chunked", "contour_chunked", "open_mesh", "StoredMesh", "FORMAT_VERSION"]

#: A window ``[p0, p1]``'s region, the points the kernel reads for its cells' corners and
#: gradients: ``p0 - _DEPTH[0]`` up to (not including) ``p1 + _DEPTH[1]``, one point either side.
_DEPTH = (1, 2)
#: The version written to a stored mesh's attributes (``misc3d_mesh``).
FORMAT_VERSION = 1
#: Rows per chunk of a stored mesh's arrays (12 MiB of float32 rows).
_ROWS = 1 << 20


class ChunkedDtypeError(TypeError, ValueError):
    """A chunked volume of a dtype that cannot be contoured (complex, object, strings): a
    ``TypeError`` as for in-memory volumes, and a ``ValueError`` like the chunked path's other
    bad-input errors."""


def _dask() -> Any:
    try:
        import dask
        import dask.array  # noqa: F401
    except ImportError:  # pragma: no cover - the extra is installed for the tests
        raise ImportError(
            "chunked volumes need Dask: pip install 'misc3d[dask]' (dask, distributed, zarr)"
        ) from None
    return dask


def _zarr() -> Any:
    try:
        import zarr
    except ImportError:  # pragma: no cover
        raise ImportError("out= and open_mesh need zarr: pip install 'misc3d[dask]'") from None
    return zarr


def _is_dask_array(a: Any) -> bool:
    return type(a).__module__.startswith("dask.") and hasattr(a, "__dask_graph__") and hasattr(a, "chunks")


def _is_zarr_array(a: Any) -> bool:
    return type(a).__module__.startswith("zarr") and hasattr(a, "shape") and hasattr(a, "chunks")


def is_chunked(a: Any) -> bool:
    """Whether ``a`` is a ``dask.array.Array`` or a ``zarr.Array``."""
    return _is_dask_array(a) or _is_zarr_array(a)


def _as_dask(a: Any, arg: str) -> Any:
    """``a`` as a 3-D dask array of known chunks and a real dtype."""
    _dask()
    import dask.array as da

    if _is_zarr_array(a):
        a = da.from_zarr(a)
    elif not _is_dask_array(a):
        a = da.asarray(np.asarray(a))
    kind = a.dtype.kind
    if kind == "c":
        raise ChunkedDtypeError(f"{arg}: complex values cannot be contoured; pass the real part or abs()")
    if kind not in "biuf":
        raise ChunkedDtypeError(f"{arg}: expected an array of real numbers, got dtype {a.dtype}")
    if a.ndim != 3:
        raise ValueError(f"{arg}: expected a 3D array, got shape {a.shape}")
    if any(np.isnan(c) for cs in a.chunks for c in cs):
        raise ValueError(
            f"{arg}: unknown chunk sizes (NaN chunks, e.g. after boolean indexing); call "
            f"{arg}.compute_chunk_sizes() first"
        )
    return a


def _thin_axes_rechunked(vol: Any) -> Any:
    """Chunks thinner than the halo's two points above a block are merged with their
    neighbours (as ``dask.array.map_overlap`` does): the mesh does not depend on the chunks."""
    from dask.array.overlap import ensure_minimum_chunksize

    new = tuple(
        cs if min(cs) >= _DEPTH[1] or len(cs) == 1 else ensure_minimum_chunksize(_DEPTH[1], cs)
        for cs in vol.chunks
    )
    return vol if new == vol.chunks else vol.rechunk(new)


# -- the blocks' windows -----------------------------------------------------------------------
#
# A block's cells are split into an interior box, whose points and gradients lie inside its own
# chunk, and up to six shell boxes along its faces. The interior is contoured by the task that
# reads the chunk, which then cuts the thin pieces of the chunk that shell boxes (its own and
# its neighbours') read, and frees the chunk; a second task per block contours the shell boxes
# from those pieces. No task holds more than one chunk, and between the two passes the workers
# hold only the pieces (about 7 % of the volume) and the meshes. A window is a box of points
# ``[[p0, p1]] * 3`` (global, inclusive) whose cells ``p0 .. p1 - 1`` are contoured; its region,
# the points the kernel reads, is one point below and one above it, inside the volume.

Window = list[list[int]]


@dataclass
class _Layout:
    """The volume's chunks: per axis, the first point of every chunk; the volume's points and
    the grids. Block ``c`` is chunk ``c``'s cells (its points and the first of the next chunk's)."""

    starts: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]
    dims: tuple[int, int, int]
    grids: Sequence[NDArray[np.float64]]

    def points(self, axis: int, i: int) -> tuple[int, int]:
        """Chunk ``i``'s points ``[s, e)`` along ``axis``."""
        s = self.starts[axis]
        return int(s[i]), int(s[i + 1]) if i + 1 < len(s) else self.dims[axis]

    def cells(self, axis: int, i: int) -> list[int]:
        """Block ``i``'s window along ``axis``: its chunk's first point to the next chunk's."""
        s, e = self.points(axis, i)
        return [s, min(e, self.dims[axis] - 1)]

    def has_cells(self, c: tuple[int, int, int]) -> bool:
        return all(self.cells(a, c[a])[0] < self.cells(a, c[a])[1] for a in range(3))

    def region(self, w: Window) -> Window:
        """The points ``[q0, q1)`` per axis that the kernel reads for window ``w``."""
        return [[max(p0 - _DEPTH[0], 0), min(p1 + _DEPTH[1], self.dims[a])] for a, (p0, p1) in enumerate(w)]


def _interior(lay: _Layout, c: tuple[int, int, int]) -> Window | None:
    """The window of block ``c``'s cells whose region lies inside its chunk (``None`` if none)."""
    w = []
    for a in range(3):
        s, e = lay.points(a, c[a])
        p0 = s + _DEPTH[0] if s > 0 else s
        p1 = e - _DEPTH[1] if e < lay.dims[a] else e - 1
        if p0 >= p1:
            return None
        w.append([p0, p1])
    return w


def _shell(lay: _Layout, c: tuple[int, int, int]) -> list[Window]:
    """Block ``c``'s cells outside its interior, as disjoint windows: the whole block when it
    has no interior, else a low and a high slab along axis 0, then along axis 1 between those,
    then along axis 2 between all four (empty slabs left out)."""
    whole = [lay.cells(a, c[a]) for a in range(3)]
    inner = _interior(lay, c)
    if inner is None:
        return [whole]
    out = []
    box = [list(r) for r in whole]
    for a in range(3):
        (b0, b1), (i0, i1) = box[a], inner[a]
        for lo, hi in ((b0, i0), (i1, b1)):
            if lo < hi:
                w = [list(r) for r in box]
                w[a] = [lo, hi]
                out.append(w)
        box[a] = [i0, i1]
    return out


def _name(c: tuple[int, int, int]) -> str:
    return f"{c[0]}.{c[1]}.{c[2]}"


def _neighbours(lay: _Layout, c: tuple[int, int, int]) -> list[tuple[int, int, int]]:
    """The chunks around chunk ``c`` and ``c`` itself."""
    n = [len(s) for s in lay.starts]
    return [
        (c[0] + d0, c[1] + d1, c[2] + d2)
        for d0 in (-1, 0, 1)
        for d1 in (-1, 0, 1)
        for d2 in (-1, 0, 1)
        if 0 <= c[0] + d0 < n[0] and 0 <= c[1] + d1 < n[1] and 0 <= c[2] + d2 < n[2]
    ]


def _cut(region: Window, lay: _Layout, c: tuple[int, int, int]) -> Window | None:
    """The points of chunk ``c`` inside ``region`` (``None`` if none), as ``[q0, q1)``."""
    out = []
    for a in range(3):
        s, e = lay.points(a, c[a])
        q0, q1 = max(region[a][0], s), min(region[a][1], e)
        if q0 >= q1:
            return None
        out.append([q0, q1])
    return out


# -- the two passes ----------------------------------------------------------------------------


@dataclass
class _Share:
    """One block's share of one level's mesh: its own vertices, its faces (ids below ``len(
    vertices)`` are its own; ``len(vertices) + r`` is ``foreign[r]``, a vertex another block
    owns), and its seam table: the keys and own ranks of its own vertices that other blocks may
    cut (those on its boundary)."""

    vertices: NDArray[np.float32]
    normals: NDArray[np.float32]
    faces: NDArray[np.int32]
    foreign: NDArray[np.uint64]
    seam_keys: NDArray[np.uint64]
    seam_ranks: NDArray[np.int64]


def _contour_window(
    arrays: list[NDArray[Any]],
    origin: list[int],
    w: Window,
    levels: Sequence[float],
    masks: list[Any],
    lay: _Layout,
) -> list[_Share]:
    """The shares of window ``w`` at every level, from ``arrays`` (the volume's points from
    ``origin``, then the array masks' in the same place)."""
    sub = arrays[0]
    grids = [np.ascontiguousarray(lay.grids[a][origin[a] : origin[a] + sub.shape[a]]) for a in range(3)]
    cells = [[w[a][0] - origin[a], w[a][1] - origin[a]] for a in range(3)]
    out = []
    for lev, m in zip(levels, masks):
        mk: NDArray[Any] | None
        if callable(m):
            mk = np.asarray(_call_on_grid(m, grids, "mask"))
            mk = mk if mk.dtype == np.bool_ else mk.astype(bool)
        else:
            mk = None if m is None else arrays[m]
        gx, gy, gz = grids
        # the kernel makes the share: own vertices kept, the others referred to by key
        shares = _native.contour3d_block(sub, float(lev), gx, gy, gz, mk, cells, origin, list(lay.dims))
        out.append(_Share(*shares))
    return out


def _first_pass(
    chunk: NDArray[Any],
    mask_chunks: list[NDArray[Any]],
    levels: Sequence[float],
    masks: list[Any],
    c: tuple[int, int, int],
    lay: _Layout,
    wants: dict[tuple[int, int, int], list[tuple[int, Window]]],
) -> tuple[list[_Share] | None, dict[str, list[tuple[int, Window, list[NDArray[Any]]]]]]:
    """Chunk ``c``'s interior shares (``None`` without an interior), and the pieces of it that
    the blocks around it read: per block, ``(shell window index, points [q0, q1), arrays)``,
    copies, so that the chunk is freed when this task ends."""
    # C order, as the in-memory mesh it equals (the kernel walks memory order)
    arrays = [np.ascontiguousarray(_check_volume(chunk, "f"))]
    arrays += [np.ascontiguousarray(m if m.dtype == np.bool_ else np.asarray(m).astype(bool)) for m in mask_chunks]
    origin = [lay.points(a, c[a])[0] for a in range(3)]
    inner = _interior(lay, c) if lay.has_cells(c) else None
    shares = None if inner is None else _contour_window(arrays, origin, inner, levels, masks, lay)
    pieces: dict[str, list[tuple[int, Window, list[NDArray[Any]]]]] = {}
    for b, cuts in wants.items():
        pieces[_name(b)] = [
            (k, q, [a[tuple(slice(q[d][0] - origin[d], q[d][1] - origin[d]) for d in range(3))].copy() for a in arrays])
            for k, q in cuts
        ]
    return shares, pieces


def _second_pass(
    pieces: list[list[tuple[int, Window, list[NDArray[Any]]]]],
    inner: list[_Share] | None,
    levels: Sequence[float],
    masks: list[Any],
    c: tuple[int, int, int],
    lay: _Layout,
) -> list[_Share]:
    """Block ``c``'s share at every level: its shell windows contoured from the pieces, joined
    with its interior's shares."""
    windows = _shell(lay, c)
    nmask = max((m for m in masks if isinstance(m, int)), default=0)
    # the dtype the first pass gave the volume's pieces (a block that is all interior has none)
    dtype = next((arrs[0].dtype for per_chunk in pieces for _, _, arrs in per_chunk), None)
    parts: list[list[_Share]] = [] if inner is None else [inner]
    for k, w in enumerate(windows):
        reg = lay.region(w)
        shape = tuple(q1 - q0 for q0, q1 in reg)
        arrays = [np.empty(shape, dtype=dtype)] + [np.empty(shape, dtype=bool) for _ in range(nmask)]
        filled = 0
        for per_chunk in pieces:
            for kk, q, arrs in per_chunk:
                if kk != k:
                    continue
                at = tuple(slice(q[d][0] - reg[d][0], q[d][1] - reg[d][0]) for d in range(3))
                for dst, src in zip(arrays, arrs):
                    dst[at] = src
                filled += arrs[0].size
        if filled != arrays[0].size:  # pragma: no cover
            raise RuntimeError("misc3d internal error (please report): a block's shell has no data")
        parts.append(_contour_window(arrays, [q0 for q0, _ in reg], w, levels, masks, lay))
    return [_join([p[lev] for p in parts]) for lev in range(len(levels))]


_Table = tuple[NDArray[np.uint64], NDArray[np.int64]]


def _seam_table(keys: list[NDArray[np.uint64]], ids: list[NDArray[np.int64]]) -> _Table:
    """Seam tables joined into one: the keys, sorted, with their vertices' ids."""
    k = np.concatenate(keys) if keys else np.zeros(0, dtype=np.uint64)
    g = np.concatenate(ids) if ids else np.zeros(0, dtype=np.int64)
    order = np.argsort(k, kind="stable")
    return k[order], g[order]


def _look_up(table: _Table, wanted: NDArray[np.uint64]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Which of the keys ``wanted`` the table holds, and their ids (meaningless where not)."""
    keys, ids = table
    if len(keys) == 0:
        return np.zeros(len(wanted), dtype=bool), np.zeros(len(wanted), dtype=np.int64)
    at = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    return keys[at] == wanted, ids[at]


def _owners(table: _Table, wanted: NDArray[np.uint64]) -> NDArray[np.int64]:
    """The ids of the keys ``wanted``, which the table must all hold."""
    hit, ids = _look_up(table, wanted)
    if not hit.all():  # pragma: no cover
        raise RuntimeError("misc3d internal error (please report): a seam vertex has no owner")
    return ids


def _join(parts: list[_Share]) -> _Share:
    """One share of a block's windows' shares: their own vertices one after another, and the
    references between them resolved through their seam tables (those to other blocks' vertices
    stay references by key)."""
    if len(parts) == 1:
        return parts[0]
    cat = np.concatenate
    nown = [len(p.vertices) for p in parts]
    voff = np.concatenate([[0], np.cumsum(nown)]).astype(np.int64)
    table = _seam_table([p.seam_keys for p in parts], [p.seam_ranks.astype(np.int64) + voff[i] for i, p in enumerate(parts)])
    total = int(voff[-1])
    faces = np.empty((sum(len(p.faces) for p in parts), 3), dtype=np.int32)
    foreign, nfar, f0 = [], 0, 0
    for i, p in enumerate(parts):
        dst = faces[f0 : f0 + len(p.faces)]
        f0 += len(p.faces)
        np.add(p.faces, np.int32(voff[i]), out=dst, casting="unsafe")
        if len(p.foreign) == 0:
            continue
        # a foreign vertex's id: the owning window's, or its place among the block's foreign
        hit, found = _look_up(table, p.foreign)
        ref = np.where(hit, found, total + nfar + np.cumsum(~hit) - 1)
        far = p.faces >= nown[i]
        dst[far] = ref[p.faces[far] - nown[i]]
        foreign.append(p.foreign[~hit])
        nfar += len(foreign[-1])
    return _Share(
        vertices=cat([p.vertices for p in parts]),
        normals=cat([p.normals for p in parts]),
        faces=faces,
        foreign=cat(foreign) if foreign else np.zeros(0, dtype=np.uint64),
        seam_keys=table[0],
        seam_ranks=table[1],
    )


# -- the graph ---------------------------------------------------------------------------------


def _prepare(
    f: Any, levels: NDArray[np.float64], grids: Sequence[NDArray[np.float64]], masks: list[Any], split: bool = False
) -> tuple[list[Any], list[tuple[int, int, int]], _Layout]:
    """The blocks' tasks (Delayed, each a list of one ``_Share`` per level) and their blocks;
    with ``split``, a block's interior and its shell are two tasks (two shares of the block, in
    that order), so that the interior's share can be written as soon as its first pass ends
    instead of waiting in memory for the block's neighbours."""
    dask = _dask()
    vol = _thin_axes_rechunked(f)
    starts = tuple(np.concatenate([[0], np.cumsum(cs)[:-1]]).astype(np.int64) for cs in vol.chunks)
    dims = tuple(int(n) for n in vol.shape)
    lay = _Layout(starts=starts, dims=dims, grids=grids)  # type: ignore[arg-type]
    chunks_v = vol.to_delayed(optimize_graph=False)
    # the array masks, each cut once (a mask given for several levels is one array)
    sources: dict[str, Any] = {}
    per_level: list[Any] = []
    for m in masks:
        if m is None or callable(m):
            per_level.append(m)
            continue
        mv = _thin_axes_rechunked(m) if m.chunks == f.chunks else m
        if mv.name not in sources:
            sources[mv.name] = mv.to_delayed(optimize_graph=False)
        per_level.append(1 + list(sources).index(mv.name))
    mask_v = list(sources.values())
    lv = [float(x) for x in levels]
    grid = [len(s) for s in starts]
    all_chunks = list(np.ndindex(*grid))
    blocks = [c for c in all_chunks if lay.has_cells(c)]
    # which pieces each chunk cuts, for which block's shell windows
    wants: dict[tuple[int, int, int], dict[tuple[int, int, int], list[tuple[int, Window]]]] = {c: {} for c in all_chunks}
    for b in blocks:
        for k, w in enumerate(_shell(lay, b)):
            reg = lay.region(w)
            for c in _neighbours(lay, b):
                q = _cut(reg, lay, c)
                if q is not None:
                    wants[c].setdefault(b, []).append((k, q))
    first = dask.delayed(_first_pass, pure=True, nout=2)
    second = dask.delayed(_second_pass, pure=True)
    inner, pieces = {}, {}
    for c in all_chunks:
        mc = [mv[c] for mv in mask_v]
        inner[c], pieces[c] = first(chunks_v[c], mc, lv, per_level, c, lay, wants[c])
    tasks, units = [], []
    for b in blocks:
        got = [pieces[c][_name(b)] for c in _neighbours(lay, b) if b in wants[c]]
        if not split:
            tasks.append(second(got, inner[b], lv, per_level, b, lay))
            units.append(b)
            continue
        if _interior(lay, b) is not None:
            tasks.append(inner[b])
            units.append(b)
        if _shell(lay, b):
            tasks.append(second(got, None, lv, per_level, b, lay))
            units.append(b)
    return tasks, units, lay


def _resolve(shares: list[_Share], voff: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    """Each share's foreign vertices' ids, through all shares' seam tables."""
    nf = sum(len(s.foreign) for s in shares)
    if nf == 0:
        return [np.zeros(0, dtype=np.int64) for _ in shares]
    table = _seam_table([s.seam_keys for s in shares], [voff[i] + s.seam_ranks for i, s in enumerate(shares)])
    return [_owners(table, s.foreign) for s in shares]


def _gather(shares: list[_Share]) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[Any]]:
    """One level's mesh from the blocks' shares (in block order), written straight into the
    mesh's arrays (no temporary copy of the mesh)."""
    counts = np.array([len(s.vertices) for s in shares], dtype=np.int64)
    voff = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    foreign = _resolve(shares, voff)
    nv = int(voff[-1])
    nf = sum(len(s.faces) for s in shares)
    itype = np.int32 if nv < 2**31 else np.int64
    v = np.empty((nv, 3), dtype=np.float32)
    n = np.empty((nv, 3), dtype=np.float32)
    fc = np.empty((nf, 3), dtype=itype)
    f0 = 0
    for i, s in enumerate(shares):
        v[voff[i] : voff[i + 1]] = s.vertices
        n[voff[i] : voff[i + 1]] = s.normals
        dst = fc[f0 : f0 + len(s.faces)]
        f0 += len(s.faces)
        own = len(s.vertices)
        # own ids shifted by the block's offset (in the mesh's index type), foreign ones looked up
        np.add(s.faces, itype(voff[i]), out=dst, casting="unsafe")
        if len(foreign[i]):
            far = s.faces >= own
            dst[far] = foreign[i][s.faces[far] - own]
    return v, n, fc


def _global_faces(f: NDArray[Any], nown: int, off: int, foreign: NDArray[np.int64]) -> NDArray[np.int64]:
    f = f.astype(np.int64)
    g = f + off
    far = f >= nown
    if far.any():
        g[far] = foreign[f[far] - nown]
    return g


def _assemble(results: list[list[_Share]], nlev: int) -> list[tuple[Any, Any, Any]]:
    return [_gather([r[lev] for r in results]) for lev in range(nlev)]


def contour_chunked(
    f: Any,
    levels: NDArray[np.float64],
    grids: Sequence[NDArray[np.float64]],
    masks: list[Any],
    out: Any = None,
    compute: bool = True,
    chunk_rows: int = _ROWS,
) -> Any:
    """The meshes of a chunked volume: a list of ``(vertices, normals, faces)`` per level, or
    (``compute=False``) a ``dask.delayed.Delayed`` that computes it, or (``out``) the
    :class:`StoredMesh` list written there."""
    dask = _dask()
    tasks, ids, lay = _prepare(f, levels, grids, masks, split=out is not None)
    if out is None:
        if not compute:
            return dask.delayed(_assemble, pure=True)(tasks, len(levels))
        # the blocks' shares come to the client, which assembles them (no worker holds the
        # whole mesh)
        return _assemble(list(dask.compute(*tasks)), len(levels))
    if not compute:
        raise ValueError(
            "compute: out= writes the mesh in two passes (their sizes come from the first), so "
            "it cannot be returned as one lazy graph; call contour3d(..., out=...) with "
            "compute=True (inside a dask.diagnostics.ProgressBar or with a Client's dashboard "
            "to follow it)"
        )
    return _write_store(tasks, ids, lay, levels, out, chunk_rows)


# -- the zarr store ----------------------------------------------------------------------------


def _codec() -> Any:
    """The mesh arrays' compressor: Blosc's LZ4 on shuffled bytes, a standard zarr codec that
    writes a mesh's float and index rows 2.5 times and reads them twice as fast as zarr's
    default zstd, and stores them smaller (5.1 MB against 6.4 MB for a 256^3 gyroid block's
    share)."""
    zarr = _zarr()
    return zarr.codecs.BloscCodec(cname="lz4", clevel=1, shuffle="shuffle")


def _store_path(out: Any) -> str:
    p = os.fspath(out)
    if not isinstance(p, str):
        raise TypeError(f"out: expected a path (str or os.PathLike) of a zarr store, got {type(out).__name__}")
    return p


def _part_task(shares: list[_Share], path: str, name: str) -> list[dict[str, Any]]:
    """Writes one block's shares to the scratch group; returns what the second pass needs:
    counts, the seam table (kept on the worker) and the vertices' bounds."""
    zarr = _zarr()
    root = zarr.open_group(path, mode="r+")
    meta = []
    for lev, s in enumerate(shares):
        g = root.require_group(f"_parts/{lev}/{name}")
        for key, arr in (
            ("vertices", s.vertices),
            ("normals", s.normals),
            ("faces", s.faces),
            ("foreign", s.foreign),
        ):
            a = np.ascontiguousarray(arr)
            # chunked as the final arrays' rows, so that pass 2 reads only the rows it writes
            rows = max(1, min(a.shape[0], _ROWS))
            z = g.create_array(
                key, shape=a.shape, dtype=a.dtype, chunks=(rows,) + a.shape[1:], overwrite=True,
                compressors=_codec(),
            )
            if a.size:
                z[...] = a
        v = s.vertices
        meta.append(
            {
                "nv": len(v),
                "nf": len(s.faces),
                "nforeign": len(s.foreign),
                "seam_keys": s.seam_keys,
                "seam_ranks": s.seam_ranks,
                "lo": v.min(axis=0).astype(np.float64) if len(v) else None,
                "hi": v.max(axis=0).astype(np.float64) if len(v) else None,
            }
        )
    return meta


def _counts(meta: list[dict[str, Any]]) -> list[tuple[int, int, int]]:
    return [(m["nv"], m["nf"], m["nforeign"]) for m in meta]


def _foreign_map(path: str, lev: int, name: str, metas: list[list[dict[str, Any]]], offs: list[int]) -> NDArray[np.int64]:
    """A block's foreign vertices' global ids, from its neighbours' seam tables."""
    zarr = _zarr()
    fk = np.asarray(zarr.open_group(path, mode="r")[f"_parts/{lev}/{name}/foreign"][...])
    if len(fk) == 0:
        return np.zeros(0, dtype=np.int64)
    table = _seam_table([m[lev]["seam_keys"] for m in metas], [o + m[lev]["seam_ranks"] for m, o in zip(metas, offs)])
    return _owners(table, fk)


def _write_rows(
    path: str,
    lev: int,
    what: str,
    row0: int,
    row1: int,
    pieces: list[tuple[str, int, int, int, int, Any]],
) -> int:
    """Writes rows ``row0:row1`` of a final array (one chunk, by this task alone) from the
    blocks' scratch parts: ``(block name, part row start, part row end, nown, voff, foreign
    ids)`` each."""
    zarr = _zarr()
    root = zarr.open_group(path, mode="r+")
    dst = root[f"{lev}/{what}"]
    rows = []
    for name, a, b, nown, off, fmap in pieces:
        src = np.asarray(root[f"_parts/{lev}/{name}/{what}"][a:b])
        if what == "faces":
            src = _global_faces(src, nown, off, fmap).astype(dst.dtype)
        rows.append(src)
    if rows:
        dst[row0:row1] = np.concatenate(rows)
    return row1 - row0


def _drop_part(path: str, lev: int, name: str, what: list[str], done: list[int]) -> int:
    """Deletes block ``name``'s scratch arrays ``what`` (``done``: the writes that read them)."""
    zarr = _zarr()
    g = zarr.open_group(path, mode="r+")[f"_parts/{lev}/{name}"]
    for key in what:
        if key in g:
            del g[key]
    return 0


def _finish(path: str, done: list[int], attrs: dict[str, Any]) -> int:
    zarr = _zarr()
    root = zarr.open_group(path, mode="r+")
    if "_parts" in root:
        del root["_parts"]
    scratch = os.path.join(path, "_parts")
    if os.path.isdir(scratch):  # pragma: no cover - zarr removed it
        shutil.rmtree(scratch, ignore_errors=True)
    # the completion marker, written last
    root.attrs.update({**attrs, "complete": True})
    return int(sum(done))


def _write_store(
    tasks: list[Any],
    ids: list[tuple[int, int, int]],
    lay: _Layout,
    levels: NDArray[np.float64],
    out: Any,
    chunk_rows: int,
) -> Any:
    dask = _dask()
    zarr = _zarr()
    path = _store_path(out)
    nlev = len(levels)
    root = zarr.open_group(path, mode="w")
    root.attrs.update({"misc3d_mesh": FORMAT_VERSION, "complete": False, "levels": [float(x) for x in levels]})
    # a block's shares (its interior's and its shell's) are next to each other in ``ids``
    names = [f"{_name(b)}-{i}" for i, b in enumerate(ids)]
    # pass 1: the blocks' shares to the scratch group; their metadata stays with the workers
    part = dask.delayed(_part_task, pure=True)
    metas = [part(t, path, nm) for t, nm in zip(tasks, names)]
    metas = list(dask.persist(*metas))
    counts = dask.compute([dask.delayed(_counts, pure=True)(m) for m in metas])[0]
    bmeta = dask.compute([dask.delayed(_bounds, pure=True)(m) for m in metas])[0]
    nb = len(ids)
    where: dict[tuple[int, int, int], list[int]] = {}
    for i, b in enumerate(ids):
        where.setdefault(b, []).append(i)
    # per block, its first share's index (the stored offsets are the blocks')
    first = np.array([where[b][0] for b in where] + [nb], dtype=np.int64)
    writes: list[Any] = []
    drops: list[Any] = []
    readers: dict[tuple[int, str], list[int]] = {}
    level_attrs = []
    for lev in range(nlev):
        nv = np.array([counts[i][lev][0] for i in range(nb)], dtype=np.int64)
        nf = np.array([counts[i][lev][1] for i in range(nb)], dtype=np.int64)
        voff = np.concatenate([[0], np.cumsum(nv)]).astype(np.int64)
        foff = np.concatenate([[0], np.cumsum(nf)]).astype(np.int64)
        V, F = int(voff[-1]), int(foff[-1])
        itype = np.int32 if V < 2**31 else np.int64
        g = root.require_group(str(lev))
        for key, shape, dt in (("vertices", (V, 3), np.float32), ("normals", (V, 3), np.float32), ("faces", (F, 3), itype)):
            g.create_array(key, shape=shape, dtype=dt, chunks=(chunk_rows, 3), overwrite=True, compressors=_codec())
        for key, offs in (("block_vertex_offsets", voff[first]), ("block_face_offsets", foff[first])):
            g.create_array(key, shape=offs.shape, dtype=np.int64, chunks=offs.shape, overwrite=True)[...] = offs
        los = [bmeta[i][lev][0] for i in range(nb) if bmeta[i][lev][0] is not None]
        his = [bmeta[i][lev][1] for i in range(nb) if bmeta[i][lev][1] is not None]
        bounds = [np.min(los, axis=0).tolist(), np.max(his, axis=0).tolist()] if los else None
        level_attrs.append({"n_vertices": V, "n_faces": F, "bounds": bounds})
        g.attrs.update({"level": float(levels[lev]), "n_vertices": V, "n_faces": F, "bounds": bounds})
        # the foreign maps: from each block's neighbours' seam tables
        fmaps: dict[int, Any] = {}
        fmap_task = dask.delayed(_foreign_map, pure=True)
        for i, b in enumerate(ids):
            if counts[i][lev][2] == 0:
                fmaps[i] = np.zeros(0, dtype=np.int64)
                continue
            # the shares of the blocks around (the block's own other share included)
            nbrs = [
                j
                for d0 in (-1, 0, 1)
                for d1 in (-1, 0, 1)
                for d2 in (-1, 0, 1)
                for j in where.get((b[0] + d0, b[1] + d1, b[2] + d2), [])
                if j != i
            ]
            fmaps[i] = fmap_task(path, lev, names[i], [metas[j] for j in nbrs], [int(voff[j]) for j in nbrs])
        write = dask.delayed(_write_rows, pure=True)
        for what, off, total in (("vertices", voff, V), ("normals", voff, V), ("faces", foff, F)):
            for r0 in range(0, total, chunk_rows):
                r1 = min(r0 + chunk_rows, total)
                lo_b = int(np.searchsorted(off, r0, side="right")) - 1
                pieces = []
                for i in range(lo_b, nb):
                    if off[i] >= r1:
                        break
                    a, e = max(r0, int(off[i])) - int(off[i]), min(r1, int(off[i + 1])) - int(off[i])
                    if e <= a:
                        continue
                    fm = fmaps[i] if what == "faces" else None
                    pieces.append((names[i], a, e, int(nv[i]), int(voff[i]), fm))
                    readers.setdefault((i, what), []).append(len(writes))
                writes.append(write(path, lev, what, r0, r1, pieces))
        # each scratch part is deleted once the final chunks that read it are written: the
        # scratch shrinks as the final arrays grow
        drop = dask.delayed(_drop_part, pure=True)
        for (i, what), at in readers.items():
            parts = [what] if what != "faces" else ["faces", "foreign"]
            drops.append(drop(path, lev, names[i], parts, [writes[k] for k in at]))
        readers.clear()
    attrs = {"levels": [float(x) for x in levels], "n_blocks": len(where), "per_level": level_attrs}
    dask.delayed(_finish, pure=True)(path, writes + drops, attrs).compute()
    return open_mesh(path)


def _bounds(meta: list[dict[str, Any]]) -> list[tuple[Any, Any]]:
    return [(m["lo"], m["hi"]) for m in meta]


# -- reading a stored mesh ---------------------------------------------------------------------


class StoredMesh:
    """One level's mesh in a zarr store written by ``contour3d(..., out=...)``, opened lazily:
    nothing is read until asked for. Made by :func:`misc3d.open_mesh`.

    Parameters
    ----------
    path : str
        The store's path.
    group : zarr.Group
        The level's group in the store.

    Attributes
    ----------
    vertices, normals : dask.array.Array
        ``(V, 3)`` float32, chunked as stored.
    faces : dask.array.Array
        ``(N, 3)`` int32 (int64 past 2**31 vertices), 0-based.
    level : float
    n_vertices, n_faces : int
    bounds : ndarray of shape (2, 3) or None
        The vertices' minimum and maximum (``None`` for an empty mesh).
    group : zarr.Group
        The level's group (``vertices``, ``normals``, ``faces``, ``block_vertex_offsets``,
        ``block_face_offsets``).
    """

    def __init__(self, group: Any, path: str) -> None:
        import dask.array as da

        self.group = group
        self.path = path
        self.level = float(group.attrs["level"])
        self.n_vertices = int(group.attrs["n_vertices"])
        self.n_faces = int(group.attrs["n_faces"])
        b = group.attrs.get("bounds")
        self.bounds = None if b is None else np.asarray(b, dtype=np.float64)
        self.vertices = da.from_zarr(group["vertices"])
        self.normals = da.from_zarr(group["normals"])
        self.faces = da.from_zarr(group["faces"])

    def __len__(self) -> int:
        return self.n_faces

    def __repr__(self) -> str:
        return f"StoredMesh({self.path!r}, level={self.level}, {self.n_vertices} vertices, {self.n_faces} faces)"

    def iter_faces(self, rows: int = _ROWS) -> Any:
        """Yields ``(faces, corners)``: row blocks of the faces and their ``(n, 3, 3)`` float32
        corner positions, reading only the vertex rows they use."""
        fz, vz = self.group["faces"], self.group["vertices"]
        for r0 in range(0, self.n_faces, rows):
            fc = np.asarray(fz[r0 : r0 + rows]).astype(np.int64)
            used, inv = np.unique(fc, return_inverse=True)
            v = np.asarray(vz.get_orthogonal_selection((used, slice(None))))
            yield fc, v[inv.reshape(-1)].reshape(-1, 3, 3)

    def load(self, **props: Any) -> Any:
        """The mesh in memory, as a :class:`Triangles3D` (``props``: its properties, e.g.
        ``color``)."""
        v = np.ascontiguousarray(self.group["vertices"][...], dtype=np.float32)
        n = np.ascontiguousarray(self.group["normals"][...], dtype=np.float32)
        f = np.asarray(self.group["faces"][...])
        if f.dtype != np.int32:
            if len(v) >= 2**31:
                raise MemoryError(f"{self.path}: {len(v)} vertices are more than a Triangles3D holds (2**31)")
            f = f.astype(np.int32)
        defaults: dict[str, Any] = {
            "color": "white",
            "color2": None,
            "alpha": 1,
            "fill": True,
            "col_mesh": None,
            "smooth": 0,
            "material": "default",
        }
        defaults.update(props)
        if any(callable(defaults[k]) for k in ("color", "color2", "col_mesh")) or props:
            return Triangles3D(v, f, normals=n, **defaults)
        return Triangles3D._trusted(v, np.ascontiguousarray(f), n, **defaults)


def _available_memory() -> int | None:
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None


def load_checked(m: StoredMesh, arg: str = "scene") -> Any:
    """``m.load()``, refused with a ``MemoryError`` when its arrays need more than half the
    memory available now."""
    need = 24 * m.n_vertices + 12 * m.n_faces
    avail = _available_memory()
    if avail is not None and need > avail // 2:
        raise MemoryError(
            f"{arg}: the stored mesh {m.path!r} needs {need / 2**30:.1f} GiB, more than half the "
            f"{avail / 2**30:.1f} GiB available; stream it with export_scene or read parts of "
            "its dask arrays"
        )
    return m.load()


def open_mesh(path: Any, level: int | None = None) -> StoredMesh | list[StoredMesh]:
    """Opens a mesh that ``contour3d(..., out=path)`` wrote, lazily.

    Parameters
    ----------
    path : str or os.PathLike
        The zarr store (a directory such as ``"mesh.zarr"``).
    level : int, optional
        Which level (its index in the ``level`` argument). By default: the one level's mesh, or
        a list with one per level when there were several.

    Returns
    -------
    StoredMesh or list of StoredMesh

    Raises
    ------
    ValueError
        ``path`` is not a misc3d mesh store, or its write did not finish (interrupted: run the
        ``contour3d(..., out=path)`` call again, which writes it anew).
    FileNotFoundError
        Nothing at ``path``.
    """
    zarr = _zarr()
    _dask()
    p = _store_path(path)
    if not os.path.exists(p) and "://" not in p:
        raise FileNotFoundError(f"path: no mesh store at {p!r}")
    try:
        root = zarr.open_group(p, mode="r")
    except Exception as e:
        raise ValueError(f"path: {p!r} is not a zarr group ({e})") from None
    attrs = dict(root.attrs)
    if "misc3d_mesh" not in attrs:
        raise ValueError(f"path: {p!r} is not a mesh store written by contour3d(..., out=...)")
    if attrs.get("complete") is not True:
        raise ValueError(
            f"path: the mesh store {p!r} is incomplete (its write was interrupted); run the "
            "contour3d(..., out=...) call again to write it anew"
        )
    if int(attrs["misc3d_mesh"]) > FORMAT_VERSION:
        raise ValueError(f"path: mesh store format {attrs['misc3d_mesh']} is newer than this misc3d reads ({FORMAT_VERSION})")
    nlev = len(attrs["levels"])
    if level is not None:
        if not 0 <= int(level) < nlev:
            raise ValueError(f"level: the store has {nlev} level(s), got index {level}")
        return StoredMesh(root[str(int(level))], p)
    meshes = [StoredMesh(root[str(i)], p) for i in range(nlev)]
    return meshes[0] if nlev == 1 else meshes


# -- streaming export --------------------------------------------------------------------------


def stream_export(m: StoredMesh, path: str, name: str, rows: int = _ROWS) -> str:
    """Writes a stored mesh to binary PLY, STL or GLB, a block of rows at a time."""
    if name == "ply":
        _stream_ply(m, path, rows)
    elif name == "stl":
        _stream_stl(m, path, rows)
    elif name == "glb":
        _stream_glb(m, path, rows)
    else:  # pragma: no cover - the caller loads the others
        raise ValueError(name)
    return path


def _stream_ply(m: StoredMesh, path: str, rows: int) -> None:
    head = (
        "ply\nformat binary_little_endian 1.0\ncomment misc3d stored mesh\n"
        f"element vertex {m.n_vertices}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        f"element face {m.n_faces}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    vrow = np.dtype([("p", "<f4", 3), ("n", "<f4", 3)])
    frow = np.dtype([("k", "u1"), ("i", "<i4", 3)], align=False)
    if m.n_vertices >= 2**31:
        raise ValueError(f"path: PLY's int vertex indices hold 2**31 vertices; this mesh has {m.n_vertices}")
    vz, nz, fz = m.group["vertices"], m.group["normals"], m.group["faces"]
    tmp = path + ".part"
    with open(tmp, "wb") as fh:
        fh.write(head.encode("ascii"))
        for r0 in range(0, m.n_vertices, rows):
            buf = np.empty(min(rows, m.n_vertices - r0), dtype=vrow)
            buf["p"] = vz[r0 : r0 + rows]
            buf["n"] = nz[r0 : r0 + rows]
            fh.write(buf.tobytes())
        for r0 in range(0, m.n_faces, rows):
            fc = np.asarray(fz[r0 : r0 + rows])
            buf = np.empty(len(fc), dtype=frow)
            buf["k"] = 3
            buf["i"] = fc
            fh.write(buf.tobytes())
    os.replace(tmp, path)


def _stream_stl(m: StoredMesh, path: str, rows: int) -> None:
    trow = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    if m.n_faces >= 2**32:
        raise ValueError(f"path: STL counts triangles in 32 bits; this mesh has {m.n_faces}")
    tmp = path + ".part"
    with open(tmp, "wb") as fh:
        fh.write(b"misc3d stored mesh".ljust(80, b" "))
        fh.write(np.uint32(m.n_faces).tobytes())
        for _, c in m.iter_faces(rows):
            buf = np.zeros(len(c), dtype=trow)
            c64 = c.astype(np.float64)
            nrm = np.cross(c64[:, 1] - c64[:, 0], c64[:, 2] - c64[:, 1])
            ln = np.linalg.norm(nrm, axis=1, keepdims=True)
            buf["n"] = np.divide(nrm, ln, out=np.zeros_like(nrm), where=ln > 0)
            buf["v"] = c
            fh.write(buf.tobytes())
    os.replace(tmp, path)


def _stream_glb(m: StoredMesh, path: str, rows: int) -> None:
    import json

    V, F = m.n_vertices, m.n_faces
    vbytes, ibytes = 12 * V, 12 * F
    total = 2 * vbytes + ibytes
    if total + 4096 >= 2**32 or V >= 2**32:
        raise ValueError(f"path: GLB holds at most 4 GiB; this mesh needs {total} bytes (write .ply instead)")
    lo, hi = (m.bounds if m.bounds is not None else np.zeros((2, 3))).tolist()
    gltf = {
        "asset": {"version": "2.0", "generator": "misc3d"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        # misc3d's z-up to glTF's y-up
        "nodes": [{"mesh": 0, "matrix": [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0}, "doubleSided": True}],
        "buffers": [{"byteLength": total}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": vbytes, "target": 34962},
            {"buffer": 0, "byteOffset": vbytes, "byteLength": vbytes, "target": 34962},
            {"buffer": 0, "byteOffset": 2 * vbytes, "byteLength": ibytes, "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": V, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": V, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5125, "count": 3 * F, "type": "SCALAR"},
        ],
    }
    js = json.dumps(gltf, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    length = 12 + 8 + len(js) + 8 + total
    tmp = path + ".part"
    with open(tmp, "wb") as fh:
        fh.write(np.array([0x46546C67, 2, length], dtype="<u4").tobytes())
        fh.write(np.array([len(js), 0x4E4F534A], dtype="<u4").tobytes())
        fh.write(js)
        fh.write(np.array([total, 0x004E4942], dtype="<u4").tobytes())
        for what in ("vertices", "normals"):
            z = m.group[what]
            for r0 in range(0, V, rows):
                fh.write(np.ascontiguousarray(z[r0 : r0 + rows], dtype="<f4").tobytes())
        fz = m.group["faces"]
        for r0 in range(0, F, rows):
            fh.write(np.ascontiguousarray(fz[r0 : r0 + rows], dtype="<u4").tobytes())
    os.replace(tmp, path)


def chunked_masks(mask: Any, nlev: int, f: Any) -> list[Any]:
    """Per level: ``None``, a function of ``(x, y, z)`` (called per block on its grid), or a
    dask array chunked like ``f``."""
    def one(m: Any) -> Any:
        if m is None or callable(m):
            return m
        a = _as_dask(m, "mask") if is_chunked(m) else None
        if a is None:
            arr = np.asarray(m)
            if arr.dtype.kind not in "biuf":
                raise TypeError(f"mask: expected booleans, got dtype {arr.dtype}")
            if arr.shape != f.shape:
                raise ValueError(f"mask: expected shape {f.shape} (the volume's), got {arr.shape}")
            import dask.array as da

            return da.from_array(arr, chunks=f.chunks)
        if a.shape != f.shape:
            raise ValueError(f"mask: expected shape {f.shape} (the volume's), got {a.shape}")
        if a.chunks != f.chunks:
            raise ValueError(
                f"mask: chunked unlike the volume (chunks {a.chunks} against {f.chunks}); "
                "rechunk it with mask.rechunk(f.chunks)"
            )
        return a

    if isinstance(mask, (list, tuple)) and len(mask) > 0 and all(
        m is None or callable(m) or is_chunked(m) or (isinstance(m, np.ndarray) and m.ndim == 3) for m in mask
    ):
        done = [one(m) for m in mask]
        return [done[i % len(done)] for i in range(nlev)]
    o = one(mask)
    return [o] * nlev


def chunked_volume(f: Any) -> Any:
    """``f`` checked, as a dask array."""
    return _as_dask(f, "f")


def grid_or_default(g: Any, n: int, arg: str, check: Callable[[Any, int, str], NDArray[np.float64]]) -> NDArray[np.float64]:
    return check(g, n, arg)
