"""The software renderer: :func:`draw_scene` (engine ``"standard"``/``"grid"``), :class:`Image`
and misc3d's lighting functions.

The work is done in Rust (``misc3d-core``'s ``view``, ``lighting`` and ``raster`` modules); this
module checks and normalises the arguments.

Differences from misc3d, on purpose:

* lighting functions return ``(N, 4)`` float RGBA arrays in [0, 1] instead of colour strings;
* the picture keeps its aspect ratio on non-square sizes (misc3d stretches the scene);
* pictures are anti-aliased, z-buffered (surfaces that intersect are drawn correctly) and
  translucent surfaces are composited per pixel back to front; triangle borders never show;
* an unknown material name is an error (misc3d silently uses ``"default"``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, Union, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._colors import ColorSpec, to_rgba
from ._limits import check_output
from ._points import Points3D
from ._progress import progress_enabled, reporting
from ._triangles import Material, MaterialSpec, Triangles3D, resolve_material, scene_list

__all__ = ["Image", "draw_scene", "phong_lighting", "persp_lighting", "current_image"]

if TYPE_CHECKING:
    from .view import Viewer

ScreenSpec = Union[Mapping[str, float], Sequence[tuple[str, float]]]

#: A scene: a mesh, a point set, or a (nested) list of them.
SceneSpec = Union[Triangles3D, Points3D, Sequence[Any]]

#: A lighting function ``f(normals, view, light, color, color2, alpha, material)`` returning
#: ``(N, 4)`` RGBA in [0, 1] (:func:`phong_lighting`, :func:`persp_lighting` or your own).
LightingFunction = Callable[..., ArrayLike]

_MAX_SIDE = 16384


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


_current: Image | None = None


def current_image() -> Image | None:
    """The last picture the standard engine drew (what ``add=True`` draws over)."""
    return _current


def _as_light(light: ArrayLike) -> list[float]:
    try:
        a = np.asarray(light, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"light: expected 3 or 4 numbers, got {light!r}") from None
    if a.ndim != 1 or len(a) not in (3, 4):
        raise ValueError(
            f"light: expected a direction of 3 numbers and an optional intensity (3 or 4 "
            f"numbers), got shape {a.shape}"
        )
    if not np.isfinite(a).all():
        raise ValueError("light: entries must be finite")
    if not np.any(a[:3]):
        raise ValueError("light: the direction must not be zero")
    if len(a) == 4 and a[3] < 0:
        raise ValueError(f"light: the intensity (4th element) must be >= 0, got {a[3]}")
    return [float(x) for x in a]


def _as_screen(screen: ScreenSpec) -> list[tuple[str, float]]:
    if isinstance(screen, Mapping):
        items = list(screen.items())
    elif isinstance(screen, (list, tuple)):
        items = []
        for e in screen:
            if not (isinstance(e, (list, tuple)) and len(e) == 2):
                raise ValueError(
                    f"screen: expected (axis, angle) pairs such as ('z', 40), got {e!r}"
                )
            items.append((e[0], e[1]))
    else:
        raise TypeError(
            "screen: expected a dict such as {'z': 40, 'x': -60} or a list of (axis, angle) "
            f"pairs, got {type(screen).__name__}"
        )
    out = []
    for axis, angle in items:
        if axis not in ("x", "y", "z"):
            raise ValueError(f"screen: unknown rotation axis {axis!r}; expected 'x', 'y' or 'z'")
        try:
            ang = float(angle)
        except (TypeError, ValueError):
            raise TypeError(f"screen: the angle for {axis!r} must be a number, got {angle!r}") from None
        if not np.isfinite(ang):
            raise ValueError(f"screen: the angle for {axis!r} must be finite")
        out.append((str(axis), ang))
    return out


def _as_lim(lim: ArrayLike | None, arg: str) -> tuple[float, float] | None:
    if lim is None:
        return None
    a = np.asarray(lim, dtype=np.float64)
    if a.shape != (2,) or not np.isfinite(a).all() or a[1] < a[0]:
        raise ValueError(f"{arg}: expected (min, max) with min <= max, got {lim!r}")
    return (float(a[0]), float(a[1]))


def _as_size(v: Any, arg: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{arg}: expected an integer number of pixels, got {v!r}")
    if not 1 <= int(v) <= _MAX_SIDE:
        raise ValueError(f"{arg}: must lie in [1, {_MAX_SIDE}], got {v}")
    return int(v)


def _one_color(spec: Any, arg: str) -> list[float]:
    c = to_rgba(spec, arg)
    if len(c) != 1:
        raise ValueError(f"{arg}: expected one colour, got {len(c)}")
    return [float(x) for x in c[0]]


def _u8(c: Sequence[float]) -> list[int]:
    return [int(np.floor(255.0 * min(max(x, 0.0), 1.0) + 0.5)) for x in c]


def _mesh_dict(t: Triangles3D) -> dict[str, Any]:
    v = t.vertices
    v = np.ascontiguousarray(v) if v.dtype in (np.float32, np.float64) else v.astype(np.float64)
    return {
        "vertices": v,
        "faces": t.faces,
        "color": np.ascontiguousarray(t.color, dtype=np.float64),
        "color2": None if t.color2 is None else np.ascontiguousarray(t.color2, dtype=np.float64),
        "alpha": np.ascontiguousarray(t.alpha, dtype=np.float64),
        "fill": bool(t.fill),
        "col_mesh": None
        if t.col_mesh is None
        else np.ascontiguousarray(t.col_mesh, dtype=np.float64),
        "smooth": int(t.smooth),
        "material": tuple(float(x) for x in t.material.as_tuple()),
    }


def _points_dict(p: Points3D) -> dict[str, Any]:
    return {
        "positions": p.positions,
        "colors": np.ascontiguousarray(p.colors, dtype=np.float64),
        "alphas": np.ascontiguousarray(p.alphas, dtype=np.float64),
        "radius": float(p.radius),
        "sprites": bool(p.sprites),
    }


@overload
def draw_scene(
    scene: SceneSpec,
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: ColorSpec | None = None,
    polynum: int = 100,
    lighting: LightingFunction | None = None,
    add: bool | Image = False,
    *,
    engine: Literal["none"],
    col_bg: ColorSpec = "transparent",
    depth: float = 0,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> SceneSpec: ...


@overload
def draw_scene(
    scene: SceneSpec,
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: ColorSpec | None = None,
    polynum: int = 100,
    lighting: LightingFunction | None = None,
    add: bool | Image = False,
    *,
    engine: Literal["view", "rgl"],
    col_bg: ColorSpec = "transparent",
    depth: float = 0,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> Viewer: ...


@overload
def draw_scene(
    scene: SceneSpec,
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: ColorSpec | None = None,
    polynum: int = 100,
    lighting: LightingFunction | None = None,
    add: bool | Image = False,
    engine: Literal["standard", "grid"] = "standard",
    col_bg: ColorSpec = "transparent",
    depth: float = 0,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> Image: ...


@overload
def draw_scene(
    scene: SceneSpec,
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: ColorSpec | None = None,
    polynum: int = 100,
    lighting: LightingFunction | None = None,
    add: bool | Image = False,
    engine: str = "standard",
    col_bg: ColorSpec = "transparent",
    depth: float = 0,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> Image | Viewer | SceneSpec: ...


def draw_scene(
    scene: SceneSpec,
    light: ArrayLike = (0, 0, 1),
    screen: ScreenSpec | None = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: ColorSpec | None = None,
    polynum: int = 100,
    lighting: LightingFunction | None = None,
    add: bool | Image = False,
    engine: str = "standard",
    col_bg: ColorSpec = "transparent",
    depth: float = 0,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
) -> Image | Viewer | SceneSpec:
    """Render a scene of meshes and point sets (misc3d's ``drawScene``).

    Parameters
    ----------
    scene : Triangles3D, Points3D or a (nested) list of them
        What to draw.
    light : (3,) or (4,) array_like
        Direction to the light in viewer coordinates (the viewer looks down the z axis from
        +z), with an optional 4th element, the intensity (default 1).
    screen : dict or list of (axis, angle) pairs
        Rotations in degrees about ``"x"``, ``"y"`` or ``"z"``, applied in order (repeats
        allowed). Default ``{"z": 40, "x": -60}``.
    scale : bool
        True scales each axis to [-1, 1] separately; False keeps the aspect ratios.
    r_mat : (4, 4) array_like
        Initial homogeneous transform applied before ``screen`` (default the identity). With
        ``add``, it is the view matrix itself, as in misc3d.
    perspective : bool
        Perspective view; ``distance`` then defaults to 0.2.
    distance : float in [0, 1]
        Amount of perspective: the viewer sits at ``1 / distance`` (0 = orthographic).
    fill : bool
        False draws every object as a wire frame in ``col_mesh``.
    xlim, ylim, zlim : (2,) array_like
        Ranges that set the scaling (nothing is clipped).
    aspect : (2,) array_like
        y-size/x-size and z-size/x-size of the enclosing box.
    col_mesh : colour
        Wire colour when ``fill`` is False (default black).
    polynum : int
        misc3d's ``polynum`` (a positive integer, default 100). In misc3d it only sets how many
        triangles go into each ``grid.polygon`` call of the grid engine (the base-graphics
        engine draws all of them in one ``polygon`` call); the batches are drawn in the same
        painter's order, so it changes nothing in the picture. Here it is checked and has no
        effect: the picture is the same for every value, in both engines.
    lighting : callable
        :func:`phong_lighting` (default), :func:`persp_lighting` or any function with their
        signature ``(normals, view, light, color, color2, alpha, material)`` returning an
        ``(N, 4)`` float RGBA array in [0, 1] (misc3d's lighting functions return colour
        strings; here they return arrays).
    add : bool or Image
        True draws over the current picture (the last :class:`Image` the standard engine
        returned) with its transform; an :class:`Image` draws over that one.
    engine : str
        ``"standard"`` (misc3d's base-graphics framing) or ``"grid"`` (its 80 % viewport);
        ``"view"``/``"rgl"`` opens the interactive viewer, ``"notebook"`` returns a notebook
        widget (:func:`misc3d.widget`, WebGL2 in the browser), ``"none"`` returns the scene.
    col_bg : colour
        Background; depth cueing blends towards its RGB (``"transparent"`` blends to white,
        as in misc3d).
    depth : float in [0, 1]
        Depth cueing: 0 none; larger values fade far triangles towards ``col_bg``.
    width, height : int
        Picture size in pixels.
    file : str or path, optional
        Also save the picture: ``.png``, or ``.svg`` (the same depth-sorted, lit triangles as
        vector paths).
    progress : bool, optional
        Show a progress bar for a picture that takes longer than 2 s (``None``: in
        interactive sessions). Ctrl-C stops large pictures in any case.

    Returns
    -------
    Image
        The picture (for the standard and grid engines).

    Raises
    ------
    ValueError, TypeError
        For bad arguments; the message names the argument.

    Examples
    --------
    misc3d's teapot as in its manual:

    >>> import misc3d
    >>> ttri = misc3d.datasets.teapot(color="red", color2="green")
    >>> img = misc3d.draw_scene(ttri, screen=[("y", -30), ("x", 40)], scale=False,
    ...                         width=300, height=300)
    >>> img.width, img.height
    (300, 300)

    Several meshes in one scene, with perspective and depth cueing, saved to a file:

    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "teapots.png"
    >>> inner = misc3d.scale_triangles(ttri, 0.5).update(color="steelblue")
    >>> img = misc3d.draw_scene([ttri.update(fill=False), inner], perspective=True, depth=0.4,
    ...                         width=300, height=300, file=out)
    >>> out.exists()
    True
    """
    from ._engines import normalize_engine

    eng = normalize_engine(engine)
    if eng == "none":
        return scene
    if eng == "notebook":
        from ._widget import widget

        return widget(
            scene, add=add, light=light, screen=screen, scale=scale, r_mat=r_mat,
            perspective=perspective, distance=distance, fill=fill, xlim=xlim, ylim=ylim,
            zlim=zlim, aspect=aspect, col_mesh=col_mesh, lighting=lighting,
            col_bg="white" if col_bg == "transparent" else col_bg, depth=depth,
        )  # fmt: skip
    if eng == "view":
        from .view import draw_scene_view

        return draw_scene_view(
            scene, add=isinstance(add, Image) or bool(add), light=light, screen=screen,
            scale=scale, r_mat=r_mat, perspective=perspective, distance=distance, fill=fill,
            xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect, col_mesh=col_mesh, polynum=polynum,
            lighting=lighting, col_bg=col_bg, depth=depth, width=width, height=height,
            file=file,
        )  # fmt: skip
    frame = "grid" if engine == "grid" else "standard"

    objects = scene_list(scene)
    meshes = [o for o in objects if isinstance(o, Triangles3D)]
    points = [o for o in objects if isinstance(o, Points3D)]
    lt = _as_light(light)
    scr = _as_screen({"z": 40, "x": -60} if screen is None else screen)
    if not isinstance(scale, (bool, np.bool_)):
        raise TypeError(f"scale: expected True or False, got {scale!r}")
    if not isinstance(fill, (bool, np.bool_)):
        raise TypeError(f"fill: expected True or False, got {fill!r}")
    if not isinstance(perspective, (bool, np.bool_)):
        raise TypeError(f"perspective: expected True or False, got {perspective!r}")
    asp = np.asarray(aspect, dtype=np.float64)
    if asp.shape != (2,) or not (np.isfinite(asp).all() and (asp > 0).all()):
        raise ValueError(f"aspect: expected two positive numbers, got {aspect!r}")
    lims = [_as_lim(xlim, "xlim"), _as_lim(ylim, "ylim"), _as_lim(zlim, "zlim")]
    if isinstance(polynum, bool) or not isinstance(polynum, (int, np.integer)) or polynum < 1:
        raise ValueError(f"polynum: expected a positive integer, got {polynum!r}")
    try:
        dep = float(depth)
    except (TypeError, ValueError):
        raise TypeError(f"depth: expected a number in [0, 1], got {depth!r}") from None
    if not 0 <= dep <= 1:
        raise ValueError(f"depth: must lie in [0, 1], got {depth}")
    w = _as_size(width, "width")
    h = _as_size(height, "height")
    if file is not None:
        suffix = os.path.splitext(os.fspath(file))[1].lower()
        if suffix not in (".png", ".svg"):
            raise ValueError(f"file: unsupported file type {suffix!r}; expected '.png' or '.svg'")
    bg = _one_color(col_bg, "col_bg")
    cm = _one_color("black" if col_mesh is None else col_mesh, "col_mesh")

    # add: draw over a picture.
    base: Image | None = None
    if isinstance(add, Image):
        base = add
    elif add is True or (isinstance(add, np.bool_) and bool(add)):
        base = _current
        if base is None:
            raise ValueError("add: there is no current picture; draw one first or pass add=image")
    elif not (add is False or isinstance(add, np.bool_)):
        raise TypeError(f"add: expected True, False or an Image, got {type(add).__name__}")

    if distance is None:
        if perspective:
            dist = 0.2
        elif base is not None and base._ctx is not None:
            dist = float(base._ctx["distance"])
        else:
            dist = 0.0
    else:
        try:
            dist = float(distance)
        except (TypeError, ValueError):
            raise TypeError(f"distance: expected a number in [0, 1], got {distance!r}") from None
    if not 0 <= dist <= 1:
        raise ValueError(f"distance: must lie in [0, 1], got {distance}")

    use_add = False
    if r_mat is None:
        rm = np.eye(4)
        if base is not None and base._ctx is not None:
            rm = base._ctx["view"]
            use_add = True
    else:
        rm = np.asarray(r_mat, dtype=np.float64)
        if rm.shape != (4, 4) or not np.isfinite(rm).all():
            raise ValueError(f"r_mat: expected a finite 4x4 matrix, got shape {rm.shape}")
        use_add = base is not None
    if base is not None:
        w, h = base.width, base.height
        if base._ctx is not None:
            frame = base._ctx["frame"]

    if lighting is None or lighting is phong_lighting:
        builtin: str | None = "phong"
    elif lighting is persp_lighting:
        builtin = "persp"
    elif callable(lighting):
        builtin = None
    else:
        raise TypeError(f"lighting: expected a lighting function, got {type(lighting).__name__}")

    # smooth = k > 1 splits each triangle into 4 ** (k - 1) (64 bytes each while lit)
    split = sum(64.0 * len(m) * 4.0 ** min(m.smooth - 1, 64) for m in meshes if m.smooth > 1)
    check_output("smooth", split, "the smoothed meshes' triangles")
    with reporting(progress_enabled(progress)):
        return _draw(
            meshes, points, lims, scr, scale, asp, rm, use_add, dist, builtin, lt, lighting,
            fill, cm, dep, bg, w, h, frame, base, file,
        )  # fmt: skip


def _draw(
    meshes: list[Triangles3D],
    points: list[Points3D],
    lims: list[tuple[float, float] | None],
    scr: list[tuple[str, float]],
    scale: bool,
    asp: NDArray[np.float64],
    rm: NDArray[np.float64],
    use_add: bool,
    dist: float,
    builtin: str | None,
    lt: list[float],
    lighting: LightingFunction | None,
    fill: bool,
    cm: list[float],
    dep: float,
    bg: list[float],
    w: int,
    h: int,
    frame: str,
    base: Image | None,
    file: str | os.PathLike[str] | None,
) -> Image:
    """The picture of :func:`draw_scene`'s checked arguments."""
    global _current
    prep = _native.render_prepare(
        [_mesh_dict(m) for m in meshes],
        [_points_dict(p) for p in points],
        lims,
        scr,
        bool(scale),
        (float(asp[0]), float(asp[1])),
        np.ascontiguousarray(rm, dtype=np.float64),
        use_add,
        dist,
    )
    if builtin is not None:
        prep.light_builtin(builtin, lt)
    else:
        assert lighting is not None
        view = np.array([0.0, 0.0, 1.0])
        for i, m in enumerate(meshes):
            normals, c, c2, a = prep.lighting_inputs(i)
            res = lighting(normals, view, np.asarray(lt), c, c2, a, m.material)
            try:
                arr = np.asarray(res, dtype=np.float64)
            except (TypeError, ValueError):
                raise TypeError(
                    "lighting: the lighting function must return an (N, 4) float RGBA array, got "
                    f"{type(res).__name__}"
                ) from None
            if arr.shape != (len(normals), 4):
                raise ValueError(
                    f"lighting: the lighting function must return an ({len(normals)}, 4) RGBA "
                    f"array in [0, 1], got shape {arr.shape}"
                )
            if not (np.isfinite(arr).all() and (arr >= 0).all() and (arr <= 1).all()):
                raise ValueError("lighting: the lighting function returned values outside [0, 1]")
            prep.set_lit(i, np.ascontiguousarray(arr))
    picture = prep.compose(bool(fill), cm, dep, bg)

    background = [0, 0, 0, 0] if bg[3] == 0 else _u8(bg)
    line_width = max(1.0, min(w, h) / 600.0)
    underlay = None
    if base is not None:
        if base._picture is not None and base._ctx is not None:
            picture = base._picture.combined(picture)
            rng = base._ctx["range"]
            background = base._ctx["background"]
            underlay = base._underlay
        else:
            underlay = base.to_numpy()
            rng = prep.plot_range()
    else:
        rng = prep.plot_range()
    rgba = picture.raster(w, h, frame, rng, background, line_width, underlay)
    img = Image(rgba, prep.returned_matrix())
    img._picture = picture
    img._underlay = underlay
    img._ctx = {
        "frame": frame,
        "range": tuple(rng),
        "background": background,
        "line_width": line_width,
        "view": prep.view_matrix() if not use_add else rm,
        "distance": prep.distance(),
    }
    _current = img
    if file is not None:
        img.save(file)
    return img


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
    lt = _as_light(light)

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
        _native.lighting_eval(
            kind, n, [float(x) for x in v], lt, c, c2, a, mat.as_tuple()
        )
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
