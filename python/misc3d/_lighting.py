"""misc3d's lighting functions, :func:`phong_lighting` (every engine's default) and
:func:`persp_lighting`, evaluated by the core's ``lighting`` module."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._camera import as_light
from ._colors import ColorSpec, to_rgba
from ._scene import Material, MaterialSpec, resolve_material

__all__ = ["LightingFunction", "lit_colors", "persp_lighting", "phong_lighting"]

#: A lighting function ``f(normals, view, light, color, color2, alpha, material)`` returning
#: ``(N, 4)`` RGBA in [0, 1] (:func:`phong_lighting`, :func:`persp_lighting` or your own).
LightingFunction = Callable[..., ArrayLike]


def lit_colors(res: Any, n: int) -> NDArray[np.float64]:
    """What a user's lighting function returned for ``n`` triangles, checked: ``(n, 4)`` RGBA
    in [0, 1].

    Raises
    ------
    TypeError
        For something that is not an array of numbers.
    ValueError
        For another shape, or values outside [0, 1].
    """
    try:
        arr = np.asarray(res, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(
            "lighting: the lighting function must return an (N, 4) float RGBA array, got "
            f"{type(res).__name__}"
        ) from None
    if arr.shape != (n, 4):
        raise ValueError(
            f"lighting: the lighting function must return an ({n}, 4) RGBA array in [0, 1], "
            f"got shape {arr.shape}"
        )
    if not (np.isfinite(arr).all() and (arr >= 0).all() and (arr <= 1).all()):
        raise ValueError("lighting: the lighting function returned values outside [0, 1]")
    return arr


def _lighting(
    kind: str,
    normals: ArrayLike,
    view: ArrayLike,
    light: ArrayLike,
    color: Any,
    color2: Any,
    alpha: ArrayLike,
    material: MaterialSpec | Material,
) -> NDArray[np.float64]:
    n = np.ascontiguousarray(np.asarray(normals, dtype=np.float64))
    if n.ndim == 1 and n.shape == (3,):
        n = n[None, :]
    if n.ndim != 2 or n.shape[1] != 3:
        raise ValueError(f"normals: expected an (N, 3) array, got shape {n.shape}")
    v = np.asarray(view, dtype=np.float64)
    if v.shape != (3,) or not np.isfinite(v).all() or not np.any(v):
        raise ValueError(f"view: expected a non-zero direction of 3 numbers, got {view!r}")
    lt = as_light(light)

    def colors(spec: Any, arg: str) -> NDArray[np.float64]:
        c = np.ascontiguousarray(to_rgba(spec, arg), dtype=np.float64)
        if len(c) not in (1, len(n)):
            raise ValueError(f"{arg}: expected 1 or {len(n)} colours, got {len(c)}")
        return c

    c = colors(color, "color")
    c2 = None if color2 is None else colors(color2, "color2")
    a = np.ascontiguousarray(np.atleast_1d(np.asarray(alpha, dtype=np.float64)))
    if a.ndim != 1 or len(a) not in (1, len(n)):
        raise ValueError(f"alpha: expected a number or {len(n)} values, got shape {a.shape}")
    if not ((a >= 0) & (a <= 1)).all():
        raise ValueError("alpha: values must lie in [0, 1]")
    mat = resolve_material(material)
    return np.asarray(
        _native.lighting_eval(kind, n, [float(x) for x in v], lt, c, c2, a, mat.as_tuple())
    )


def phong_lighting(
    normals: ArrayLike,
    view: ArrayLike,
    light: ArrayLike,
    color: ColorSpec,
    color2: ColorSpec | None = None,
    alpha: ArrayLike = 1.0,
    material: MaterialSpec | Material = "default",
) -> NDArray[np.float64]:
    """misc3d's ``phongLighting``: ambient, diffuse and specular light per triangle.

    Parameters
    ----------
    normals : (N, 3) array_like
        Unit normals.
    view : (3,) array_like
        Direction to the viewer.
    light : (3,) or (4,) array_like
        Direction to the light, with an optional intensity.
    color, color2 : colour spec
        Colours of the sides facing along the normals (``N · view > 0``) and against them
        (``None``: the same as ``color``); 1 or N colours.
    alpha : float or (N,) array_like
        Opacity (multiplied with the colours' own alpha).
    material : str, mapping or Material
        ``"default"``, ``"dull"``, ``"shiny"``, ``"metal"`` or the constants.

    Returns
    -------
    (N, 4) ndarray of float64
        Straight RGBA in [0, 1]: ``min(LI((ambient + Id + sr Is) C + (1 - sr) Is), 1)``
        with ``Id = diffuse max(N·L, 0)``, ``Is = specular |N·H|^exponent``. (misc3d returns
        colour strings.)

    Examples
    --------
    A face turned to the light and the viewer is lit at its brightest:

    >>> import numpy as np
    >>> import misc3d
    >>> normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    >>> rgba = misc3d.phong_lighting(normals, (0, 0, 1), (0, 0, 1), "red", "green", 1.0)
    >>> rgba.round(3).tolist()
    [[1.0, 0.1, 0.1, 1.0], [0.1, 1.0, 0.1, 1.0]]
    """
    return _lighting("phong", normals, view, light, color, color2, alpha, material)


def persp_lighting(
    normals: ArrayLike,
    view: ArrayLike,
    light: ArrayLike,
    color: ColorSpec,
    color2: ColorSpec | None = None,
    alpha: ArrayLike = 1.0,
    material: MaterialSpec | Material = "default",
) -> NDArray[np.float64]:
    """misc3d's ``perspLighting``: ``I = (max(1 + N·L, 0) / 2) ^ (exponent · 3 / 40)``,
    colour ``I · LI · C`` (clamped to [0, 1], where misc3d raises an error).

    Parameters
    ----------
    normals : (N, 3) array_like of float
        The triangles' normals.
    view : (3,) array_like of float
        The direction to the viewer.
    light : (3,) or (4,) array_like of float
        The direction to the light, with an optional intensity.
    color, color2 : colour spec
        Front and back colours (one, or one per normal).
    alpha : float or (N,) array_like
        Opacity in [0, 1].
    material : str, Material or mapping
        ``"default"``, ``"dull"``, ``"shiny"``, ``"metal"`` or the constants.

    Returns
    -------
    (N, 4) ndarray of float64
        Straight RGBA in [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    >>> misc3d.persp_lighting(normals, (0, 0, 1), (0, 0, 1), "white", None, 1.0).round(3).tolist()
    [[1.0, 1.0, 1.0, 1.0], [0.595, 0.595, 0.595, 1.0]]
    """
    return _lighting("persp", normals, view, light, color, color2, alpha, material)
