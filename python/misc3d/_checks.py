"""The argument rules every public function shares, each written once.

* keywords: an unknown keyword raises a ``TypeError`` naming the public function and the
  nearest valid name (:func:`unexpected_keyword`, :func:`strict_keywords`);
* warnings point at the user's line (:func:`user_stacklevel`);
* grids (``x``, ``y``, ``z``, slices3d's spacing grids): :func:`grid`, with the core's messages;
* volumes: the dtypes the core reads in place (:func:`volume`).

This module imports no other module of the package.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "call_on_grid",
    "grid",
    "keyword_names",
    "strict_keywords",
    "unexpected_keyword",
    "user_stacklevel",
    "volume",
]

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


def keyword_names(fn: Callable[..., Any]) -> frozenset[str]:
    """The names ``fn`` takes as keywords."""
    return frozenset(
        p.name
        for p in inspect.signature(fn).parameters.values()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    )


F = TypeVar("F", bound=Callable[..., Any])


def strict_keywords(fn: F) -> F:
    """Wraps a public function without ``**kwargs`` so that an unknown keyword raises a
    ``TypeError`` naming it and suggesting the nearest valid name (Python's own error has no
    suggestion). The signature and docstring are kept."""
    names = keyword_names(fn)

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        for k in kwargs:
            if k not in names:
                raise unexpected_keyword(fn.__name__, k, names)
        return fn(*args, **kwargs)

    return cast(F, wrapper)


def grid(g: ArrayLike | None, n: int, arg: str) -> NDArray[np.float64]:
    """The grid ``g`` of ``n`` points as float64 (``None``: ``0..n-1``).

    Raises
    ------
    TypeError
        For values that are not numbers.
    ValueError
        For a grid that is not 1-D, has another length than ``n``, or is not finite and
        strictly increasing (the messages are the core's: ``misc3d_core::isosurface``).
    """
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
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        raise ValueError(f"{arg}: grid values must be finite, got {a[bad[0]]}")
    if n > 1 and not np.all(np.diff(a) > 0):
        i = int(np.flatnonzero(np.diff(a) <= 0)[0]) + 1
        raise ValueError(
            f"{arg}: grid must be strictly increasing, but element {i} ({a[i]}) <= "
            f"element {i - 1} ({a[i - 1]})"
        )
    return a


def call_on_grid(
    fun: Callable[..., Any], grids: Sequence[NDArray[np.float64]], arg: str
) -> NDArray[Any]:
    """``fun(x, y, z)`` on the full grid (``np.meshgrid(..., indexing="ij")``), broadcast to
    the grid's shape.

    Raises
    ------
    ValueError
        When the result cannot take the grid's shape.
    """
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


def volume(
    v: Any, arg: str, ndims: tuple[int, ...] = (3,), nonempty: bool = False, hint: str = ""
) -> NDArray[Any]:
    """``v`` as an ndarray of a dtype the core reads in place, whatever its strides (no copy for
    float32/64, integer and bool arrays in native byte order; memmaps stay memmaps).

    Other floats become float32 (float16) or float64 (longer ones), arrays of Python numbers
    (dtype object) float64, and foreign byte orders native.

    Parameters
    ----------
    v : array_like
        The volume.
    arg : str
        The argument's name, for messages.
    ndims : tuple of int
        The numbers of dimensions accepted.
    nonempty : bool
        Refuse an axis of length 0.
    hint : str
        Added to the message about the number of dimensions (``" (or a function of x, y, z)"``).

    Raises
    ------
    TypeError
        For complex values or values that are not numbers.
    ValueError
        For another number of dimensions, or an empty axis with ``nonempty``.
    """
    a = v if isinstance(v, np.ndarray) else np.asarray(v)
    if a.dtype.kind == "c":
        raise TypeError(f"{arg}: complex values cannot be drawn; pass the real part or abs()")
    if a.dtype.kind == "O":
        try:
            a = a.astype(np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"{arg}: expected an array of real numbers, got dtype object") from None
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{arg}: expected an array of real numbers, got dtype {a.dtype}")
    if a.ndim not in ndims:
        want = " or ".join(f"{d}D" for d in ndims)
        raise ValueError(f"{arg}: expected a {want} array{hint}, got shape {a.shape}")
    if nonempty and 0 in a.shape:
        raise ValueError(f"{arg}: empty axis in shape {a.shape}")
    if a.dtype.kind == "f" and a.dtype.itemsize not in (4, 8):
        a = a.astype(np.float32 if a.dtype.itemsize < 4 else np.float64)
    if not a.dtype.isnative:
        a = a.astype(a.dtype.newbyteorder("="))
    return a
