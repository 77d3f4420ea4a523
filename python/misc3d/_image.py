"""``Image``: a picture (what the standard engine draws, and slices3d's planes)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native

__all__ = ["Image"]


class Image:
    """A rendered picture: what :func:`draw_scene` returns for the standard engine.

    Parameters
    ----------
    rgba : (H, W, 4) ndarray of uint8
        The pixels, straight (not premultiplied) RGBA.
    transform : (4, 4) array_like or None
        The viewing transformation (misc3d's return value ``t(rot.mat)``, as for ``persp``).

    Notes
    -----
    Pictures made by :func:`draw_scene` also remember what they show, so ``add=True`` (or
    ``add=image``) redraws the old and the new objects together with correct occlusion.

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> img = misc3d.draw_scene(misc3d.datasets.teapot(), width=120, height=80)
    >>> img.to_numpy().shape, img.to_numpy().dtype
    ((80, 120, 4), dtype('uint8'))
    >>> img.transform.shape
    (4, 4)
    >>> img.png_bytes()[:4]
    b'\x89PNG'
    """

    __slots__ = ("_rgba", "_transform", "_picture", "_ctx", "_underlay")

    def __init__(self, rgba: ArrayLike, transform: ArrayLike | None = None) -> None:
        a = np.asarray(rgba)
        if a.ndim != 3 or a.shape[2] != 4:
            raise ValueError(f"rgba: expected an (H, W, 4) array, got shape {a.shape}")
        if a.dtype != np.uint8:
            raise TypeError(f"rgba: expected dtype uint8, got {a.dtype}")
        if a.shape[0] < 1 or a.shape[1] < 1:
            raise ValueError(f"rgba: the picture must not be empty, got shape {a.shape}")
        self._rgba: NDArray[np.uint8] = np.ascontiguousarray(a)
        if transform is not None:
            t = np.asarray(transform, dtype=np.float64)
            if t.shape != (4, 4):
                raise ValueError(f"transform: expected a 4x4 matrix, got shape {t.shape}")
            self._transform: NDArray[np.float64] | None = t
        else:
            self._transform = None
        self._picture: Any = None
        self._ctx: dict[str, Any] | None = None
        self._underlay: NDArray[np.uint8] | None = None

    @property
    def transform(self) -> NDArray[np.float64] | None:
        """The 4×4 viewing transformation misc3d returns (``t(rot.mat)``), or ``None``."""
        return self._transform

    @property
    def width(self) -> int:
        """Width in pixels."""
        return int(self._rgba.shape[1])

    @property
    def height(self) -> int:
        """Height in pixels."""
        return int(self._rgba.shape[0])

    def to_numpy(self) -> NDArray[np.uint8]:
        """The ``(H, W, 4)`` uint8 RGBA pixels (the picture's own array, not a copy)."""
        return self._rgba

    def png_bytes(self) -> bytes:
        """The picture encoded as PNG."""
        return bytes(_native.png_encode(self._rgba))

    def save(self, path: str | os.PathLike[str]) -> str:
        """Writes the picture as PNG to ``path`` (which must end in ``.png``).

        SVG output of the same picture comes from ``draw_scene(..., file="x.svg")``.

        Returns
        -------
        str
            The path written.
        """
        p = os.fspath(path)
        suffix = os.path.splitext(p)[1].lower()
        if suffix == ".svg" and self._picture is not None:
            # (made whole in memory, then written whole or not at all: see export_scene)
            _native.write_file(p, self._svg().encode("utf-8"))
            return p
        if suffix != ".png":
            raise ValueError(f"path: unsupported file type {suffix!r}; expected '.png'")
        _native.write_file(p, self.png_bytes())
        return p

    def _svg(self) -> str:
        if self._picture is None or self._ctx is None:
            raise ValueError("file: SVG output needs a picture drawn by draw_scene")
        c = self._ctx
        return str(
            self._picture.svg(
                self.width, self.height, c["frame"], c["range"], c["background"], c["line_width"]
            )
        )

    def _repr_png_(self) -> bytes:
        return self.png_bytes()

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> NDArray[Any]:
        """The ``(H, W, 4)`` uint8 RGBA pixels, so that ``np.asarray(img)`` and
        ``plt.imshow(img)`` work (a copy only where ``dtype`` or ``copy=True`` asks for one)."""
        if copy is True:
            return np.array(self._rgba, dtype=dtype, copy=True)
        if dtype is not None and np.dtype(dtype) != self._rgba.dtype:
            if copy is False:
                raise ValueError(f"Image: cannot give dtype {np.dtype(dtype)} without a copy")
            return self._rgba.astype(dtype)
        return self._rgba

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(height, width, 4)``, the shape of the pixel array."""
        h, w, c = self._rgba.shape
        return (int(h), int(w), int(c))

    def __repr__(self) -> str:
        return f"Image({self.width}x{self.height})"
