"""The standard engine, the software renderer: :func:`draw_scene` (engine ``"standard"``/
``"grid"``), drawing :class:`~misc3d.Image` pictures.

The work is done in Rust (``misc3d-core``'s ``view``, ``lighting`` and ``raster`` modules); this
module checks and normalises the arguments (the view arguments in :mod:`misc3d._camera`, as
every engine does). ``draw_scene(..., engine="view"|"notebook"|"none")`` hands the scene to
:func:`misc3d._engines.render`.

Differences from misc3d, on purpose:

* lighting functions return ``(N, 4)`` float RGBA arrays in [0, 1] instead of colour strings;
* the picture keeps its aspect ratio on non-square sizes (misc3d stretches the scene);
* pictures are anti-aliased, z-buffered (surfaces that intersect are drawn correctly) and
  translucent surfaces are composited per pixel back to front; triangle borders never show;
* an unknown material name is an error (misc3d silently uses ``"default"``).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _engines
from . import _misc3d as _native
from ._camera import (
    ScreenSpec,
    as_polynum,
    as_size,
    check_view,
    mesh_dict,
    one_color,
    points_dict,
    u8,
)
from ._colors import ColorSpec
from ._image import Image
from ._lighting import LightingFunction, lit_colors, persp_lighting, phong_lighting
from ._limits import check_output
from ._parts import scene_list
from ._progress import progress_enabled, reporting
from ._scene import Points3D, SceneSpec, Triangles3D

if TYPE_CHECKING:
    # (the return type of engine="view" only: the standard engine never calls the viewer)
    from .view import Viewer

__all__ = ["Image", "draw_scene", "phong_lighting", "persp_lighting", "current_image"]


_current: Image | None = None


def current_image() -> Image | None:
    """The last picture the standard engine drew (what ``add=True`` draws over)."""
    return _current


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
    eng = _engines.normalize_engine(engine)
    if eng == "notebook":
        return _engines.render(
            scene, "notebook", add=add, light=light, screen=screen, scale=scale, r_mat=r_mat,
            perspective=perspective, distance=distance, fill=fill, xlim=xlim, ylim=ylim,
            zlim=zlim, aspect=aspect, col_mesh=col_mesh, lighting=lighting,
            col_bg="white" if col_bg == "transparent" else col_bg, depth=depth,
        )  # fmt: skip
    if eng == "view":
        return _engines.render(
            scene, "view", add=isinstance(add, Image) or bool(add), light=light, screen=screen,
            scale=scale, r_mat=r_mat, perspective=perspective, distance=distance, fill=fill,
            xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect, col_mesh=col_mesh, polynum=polynum,
            lighting=lighting, col_bg=col_bg, depth=depth, width=width, height=height,
            file=file,
        )  # fmt: skip
    if eng == "none":
        return scene
    frame = "grid" if engine == "grid" else "standard"

    objects = scene_list(scene)
    meshes = [o for o in objects if isinstance(o, Triangles3D)]
    points = [o for o in objects if isinstance(o, Points3D)]
    va = check_view(
        light=light, screen=screen, scale=scale, r_mat=r_mat, perspective=perspective,
        distance=distance, fill=fill, xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect,
        depth=depth,
    )  # fmt: skip
    lt, scr, scale, fill, asp, lims, dep = va.light, va.screen, va.scale, va.fill, va.aspect, va.lims, va.depth
    as_polynum(polynum)
    w = as_size(width, "width")
    h = as_size(height, "height")
    if file is not None:
        suffix = os.path.splitext(os.fspath(file))[1].lower()
        if suffix not in (".png", ".svg"):
            raise ValueError(f"file: unsupported file type {suffix!r}; expected '.png' or '.svg'")
    bg = one_color(col_bg, "col_bg")
    cm = one_color("black" if col_mesh is None else col_mesh, "col_mesh")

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

    if va.distance is None and not perspective and base is not None and base._ctx is not None:
        dist = float(base._ctx["distance"])
    else:
        dist = va.default_distance()

    use_add = False
    rm: NDArray[np.float64] = np.eye(4)
    if va.r_mat is not None:
        rm = va.r_mat
        use_add = base is not None
    elif base is not None and base._ctx is not None:
        rm = base._ctx["view"]
        use_add = True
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
        [mesh_dict(m) for m in meshes],
        [points_dict(p) for p in points],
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
            prep.set_lit(i, np.ascontiguousarray(lit_colors(res, len(normals))))
    picture = prep.compose(bool(fill), cm, dep, bg)

    background = [0, 0, 0, 0] if bg[3] == 0 else u8(bg)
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


# the standard engine: draw_scene(..., engine="standard") for every function that draws
_engines.provides("scene", "standard")(draw_scene)
