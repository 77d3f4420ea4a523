"""Ceilings on what one call may build: refuse early with a ``MemoryError`` instead of
growing until the machine runs out of memory.

The builders whose output grows with their arguments (:func:`contour3d` with many levels or a
large volume, :func:`parametric3d`'s ``n``, :func:`surface_triangles`' grids, :func:`image3d`'s
points, :meth:`Viewer.screenshot`'s size) estimate the bytes of their output before they
allocate it, and refuse work whose estimate exceeds the output limit (default 4 GiB). The
limit is a process-wide setting (:func:`set_output_limit`, or the environment variable
``MISC3D_MAX_OUTPUT_BYTES`` read at import) that :func:`output_limit` overrides for a block
of code (per thread and per asyncio task: a ``ContextVar``).
"""

from __future__ import annotations

import contextvars
import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from . import _misc3d as _native

__all__ = [
    "DEFAULT_OUTPUT_LIMIT",
    "get_output_limit",
    "set_output_limit",
    "output_limit",
    "check_output",
]

#: The default output limit in bytes (4 GiB).
DEFAULT_OUTPUT_LIMIT = 4 << 30

_ENV = "MISC3D_MAX_OUTPUT_BYTES"


def _parse(value: object, arg: str) -> int:
    if isinstance(value, bool):
        raise TypeError(f"{arg}: expected a number of bytes, got {value!r}")
    try:
        n = int(value)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise TypeError(f"{arg}: expected a number of bytes, got {value!r}") from None
    if isinstance(value, float) and value != n:
        raise ValueError(f"{arg}: expected a whole number of bytes, got {value!r}")
    if n <= 0:
        raise ValueError(f"{arg}: expected a positive number of bytes, got {value!r}")
    return n


def _from_env() -> int:
    raw = os.environ.get(_ENV)
    if raw is None or raw.strip() == "":
        return DEFAULT_OUTPUT_LIMIT
    try:
        return _parse(float(raw) if any(c in raw for c in ".eE") else int(raw), _ENV)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{_ENV}: expected a positive number of bytes, got {raw!r} ({e})") from None


_limit = _from_env()
_override: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "misc3d_output_limit", default=None
)


def get_output_limit() -> int:
    """The output limit in force here, in bytes (see :func:`set_output_limit`).

    Returns
    -------
    int
        The limit of this thread or task (inside :func:`output_limit`), else the process's.

    Examples
    --------
    >>> import misc3d
    >>> misc3d.get_output_limit() > 0
    True
    """
    o = _override.get()
    return _limit if o is None else o


def set_output_limit(nbytes: int | None) -> int:
    """Sets the process-wide output limit and returns the previous one.

    Parameters
    ----------
    nbytes : int or None
        The most bytes one call may build (its estimate), e.g. ``16 << 30`` for 16 GiB;
        ``None`` restores the default (:data:`DEFAULT_OUTPUT_LIMIT`).

    Returns
    -------
    int
        The previous process-wide limit.
    """
    global _limit
    old = _limit
    _limit = DEFAULT_OUTPUT_LIMIT if nbytes is None else _parse(nbytes, "nbytes")
    return old


@contextmanager
def output_limit(nbytes: int) -> Iterator[int]:
    """Raises (or lowers) the output limit inside a ``with`` block, for this thread/task only.

    Parameters
    ----------
    nbytes : int
        The limit in bytes inside the block.

    Yields
    ------
    int
        The limit in force inside the block.

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> g = np.mgrid[-2:2:20j, -2:2:20j, -2:2:20j]
    >>> vol = (g**2).sum(axis=0)  # r^2 on a 20^3 grid
    >>> with misc3d.output_limit(1000):  # far too small for 40 levels
    ...     misc3d.contour3d(vol, np.linspace(0.5, 4, 40), engine="none")
    Traceback (most recent call last):
    ...
    MemoryError: ...
    >>> with misc3d.output_limit(32 << 30) as limit:
    ...     shells = misc3d.contour3d(vol, np.linspace(0.5, 4, 40), engine="none")
    >>> limit, len(shells)
    (34359738368, 40)
    """
    token = _override.set(_parse(nbytes, "nbytes"))
    try:
        yield get_output_limit()
    finally:
        _override.reset(token)


def _fmt(n: float) -> str:
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{int(n)} bytes"


def check_output(arg: str, nbytes: float, what: str) -> None:
    """Refuses work whose estimated output (``nbytes``) exceeds the limit.

    Raises
    ------
    MemoryError
        Naming ``arg``, the estimate and the limit, and how to raise it.
    """
    limit = get_output_limit()
    if nbytes > limit:
        raise MemoryError(
            f"{arg}: {what} would need about {_fmt(nbytes)} (estimate), above misc3d's output "
            f"limit of {_fmt(limit)}; if you mean it, raise the limit with "
            f"misc3d.set_output_limit(nbytes), `with misc3d.output_limit(nbytes):` or the "
            f"{_ENV} environment variable"
        )


#: Bytes per vertex of contour3d's output: float32 position and normal (24 bytes) and about
#: two int32 triangles (24 bytes); a closed surface has twice as many triangles as vertices.
CONTOUR_BYTES_PER_VERTEX = 48
#: What each level's mesh costs besides its arrays (the Triangles3D and its properties).
_PER_MESH = 4096


def check_contour(vol: object, levels: object, per_vertex: float = CONTOUR_BYTES_PER_VERTEX) -> None:
    """Refuses contouring whose output would exceed the output limit.

    A cheap bound first (every grid edge cut at every level); only when it exceeds the limit
    are the cut edges counted (natively, one pass over the volume without making a mesh).

    Raises
    ------
    MemoryError
        Naming ``level`` (several levels) or ``f`` (one), the estimate and the limit.
    """
    a = np.asarray(vol)
    lv = np.ascontiguousarray(levels, dtype=np.float64).ravel()
    nlev = len(lv)
    edges = 3 * a.size
    if (per_vertex * edges + _PER_MESH) * nlev <= get_output_limit():
        return
    nv = int(_native.contour_vertex_count(a, lv))
    arg = "level" if nlev > 1 else "f"
    check_output(
        arg,
        per_vertex * nv + _PER_MESH * nlev,
        f"the isosurfaces at {nlev} level{'s' if nlev > 1 else ''} ({nv} vertices in all)",
    )
