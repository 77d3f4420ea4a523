"""A scene as the browser viewer (``_static/misc3d.js``) takes it: a small JSON-able spec whose
geometry is binary (float32 positions and normals, uint32 triangle indices, uint8 RGBA colours).

The one-file page (:mod:`misc3d._html`) writes the buffers inline as base64 of their deflated
bytes; the notebook widget (:mod:`misc3d._widget`) sends them as binary widget buffers. Both
take the spec from :func:`scene_spec`, which reuses draw_scene's argument checks and its
native view setup (``render_prepare``), so the first picture is draw_scene's view.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _misc3d as _native
from ._camera import ViewArgs, check_view, mesh_dict, one_color, points_dict
from ._colors import to_rgba
from ._lighting import phong_lighting
from ._parts import scene_list
from ._scene import Points3D, Triangles3D

__all__ = ["scene_spec", "MAX_BUFFER_BYTES", "mesh_spec", "points_spec", "View"]

#: The largest single buffer sent to a browser (1 GiB): larger typed arrays and WebGL buffers
#: fail in current browsers (and a base64 string of it would pass V8's string limit).
MAX_BUFFER_BYTES = 2**30


def _u8(c: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Colours in [0, 1] to bytes, as misc3d's ``rgb()`` rounds them."""
    return np.floor(255.0 * np.clip(c, 0.0, 1.0) + 0.5).astype(np.uint8)


def _rgba(color: NDArray[np.float64], alpha: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """The colours with ``alpha`` folded into their alpha: ``(1, 4)`` or ``(n, 4)``."""
    if len(color) == 1 and len(alpha) == 1:
        out = np.array(color, dtype=np.float64)
    else:
        out = np.array(np.broadcast_to(color, (n, 4)), dtype=np.float64)
    out[:, 3] = out[:, 3] * alpha
    return out


def _check_size(arr: NDArray[Any], what: str) -> None:
    if arr.nbytes > MAX_BUFFER_BYTES:
        raise ValueError(
            f"scene: {what} needs a {arr.nbytes / 2**30:.2f} GiB buffer; browsers take at most "
            f"{MAX_BUFFER_BYTES / 2**30:g} GiB per buffer: split the mesh or draw fewer "
            "triangles (e.g. a coarser contour3d grid)"
        )


def _pretty(lo: float, hi: float, n: int = 5) -> NDArray[np.float64]:
    """About ``n`` round tick values in ``[lo, hi]`` (the step of R's ``pretty``: 1, 2 or 5
    times a power of 10; only the ticks inside the range)."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return np.array([lo]) if math.isfinite(lo) else np.array([])
    cell = (hi - lo) / n
    u = 10.0 ** math.floor(math.log10(cell))
    # R's pretty(): high.u.bias 1.5, u5.bias 0.5 + 1.5 * 1.5
    h, h5 = 1.5, 2.75
    step = u
    if 2 * u - cell < h * (cell - step):
        step = 2 * u
        if 5 * u - cell < h5 * (cell - step):
            step = 5 * u
            if 10 * u - cell < h * (cell - step):
                step = 10 * u
    first = math.ceil(lo / step - 1e-9) * step
    ticks = np.arange(first, hi + step * 1e-9, step)
    ticks[np.abs(ticks) < step * 1e-9] = 0.0
    return ticks


class View:
    """draw_scene's view of a scene (matrix, perspective distance and plot range) and the model
    space the buffers are written in: ``model = (data - center) * factor``."""

    def __init__(self, objects: list[Any], va: ViewArgs) -> None:
        self.light = list(va.light)
        if len(self.light) == 3:
            self.light.append(1.0)
        scr, scale, asp, lims = va.screen, va.scale, va.aspect, va.lims
        dist = va.default_distance()
        rm = np.eye(4) if va.r_mat is None else va.r_mat
        meshes = [o for o in objects if isinstance(o, Triangles3D)]
        points = [o for o in objects if isinstance(o, Points3D)]
        # The view needs only the ranges: one triangle per mesh spanning its bounds keeps
        # render_prepare (which also lights and smooths) cheap for big meshes.
        proxies = []
        for m in meshes:
            b = m.bounds()
            proxy = Triangles3D(np.array([b[0], b[1], b[1]]), np.array([[0, 1, 2]]))
            proxies.append(mesh_dict(proxy))
        pts = []
        for p in points:
            ok = np.isfinite(p.positions).all(axis=1)
            if ok.any():
                q = p.positions[ok]
                pts.append(
                    points_dict(Points3D(np.stack([q.min(axis=0), q.max(axis=0)]), p.colors[:1]))
                )
        prep = _native.render_prepare(
            proxies, pts, lims, scr, bool(scale), (float(asp[0]), float(asp[1])),
            np.ascontiguousarray(rm), False, dist,
        )  # fmt: skip
        self.matrix = np.asarray(prep.view_matrix(), dtype=np.float64)
        self.range = tuple(float(x) for x in prep.plot_range())
        self.distance = float(prep.distance())
        # The data box: the limits where given, else the objects' bounds.
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        for m in meshes:
            b = m.bounds()
            lo, hi = np.minimum(lo, b[0]), np.maximum(hi, b[1])
        for p in points:
            ok = np.isfinite(p.positions).all(axis=1)
            if ok.any():
                lo = np.minimum(lo, p.positions[ok].min(axis=0))
                hi = np.maximum(hi, p.positions[ok].max(axis=0))
        for k, lim in enumerate(lims):
            if lim is not None:
                lo[k], hi[k] = lim
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            lo, hi = np.zeros(3), np.ones(3)
        self.lo, self.hi = lo, hi
        self.center = (lo + hi) / 2
        half = float(np.max(hi - lo)) / 2
        self.factor = 1.0 / half if half > 0 else 1.0
        # K = M0 . (model -> data)
        back = np.eye(4)
        back[:3, :3] /= self.factor
        back[:3, 3] = self.center
        self.K = self.matrix @ back
        lin = self.matrix[:3, :3]
        self.lin_scale = float(abs(np.linalg.det(lin)) ** (1.0 / 3.0))
        self.nrm_view = np.linalg.inv(lin).T  # data normals -> view normals

    def to_model(self, p: NDArray[Any]) -> NDArray[np.float32]:
        return np.ascontiguousarray(
            (np.asarray(p, dtype=np.float64) - self.center) * self.factor, dtype=np.float32
        )

    def corners(self) -> NDArray[np.float64]:
        c = np.array(
            [[x, y, z] for x in (self.lo[0], self.hi[0]) for y in (self.lo[1], self.hi[1])
             for z in (self.lo[2], self.hi[2])]
        )  # fmt: skip
        return (c - self.center) * self.factor

    def depth_range(self) -> float:
        """A bound on |view z| over the box under any turn (its corners' largest norm)."""
        v = self.corners() @ self.K[:3, :3].T + self.K[:3, 3]
        r = float(np.max(np.linalg.norm(v, axis=1)))
        return 1.05 * r + 1e-6 if r > 0 else 1.0


def mesh_spec(
    t: Triangles3D, view: View, index: int, fill: bool = True, col_mesh: Any = None
) -> tuple[dict[str, Any], list[str]]:
    """One mesh for the browser; returns the spec and any warnings."""
    notes: list[str] = []
    v = np.asarray(t.vertices, dtype=np.float64)
    f = np.asarray(t.faces, dtype=np.int64)
    n = len(f)
    front = _rgba(t.color, t.alpha, n)
    back = None if t.color2 is None else _rgba(t.color2, t.alpha, n)
    bad_v: NDArray[np.bool_] = np.asarray(~np.isfinite(v).all(axis=1))
    keep: NDArray[np.bool_] = np.ones(n, dtype=bool)
    if bad_v.any():
        keep = np.asarray(~bad_v[f].any(axis=1))
        notes.append(
            f"scene: mesh {index} has {int(bad_v.sum())} vertices that are not finite; the "
            f"{int((~keep).sum())} triangles that use them are left out"
        )
        f = f[keep]
        if len(front) > 1:
            front = front[keep]
        if back is not None and len(back) > 1:
            back = back[keep]
        n = len(f)
    translucent = bool((front[:, 3] < 1).any() or (back is not None and (back[:, 3] < 1).any()))
    per_face = len(front) > 1 or (back is not None and len(back) > 1)
    smooth = min(int(t.smooth), 2)
    split = smooth == 1 or (per_face and smooth == 0)
    spec: dict[str, Any] = {
        "index": index,
        "n_triangles": int(n),
        "material": [float(x) for x in t.material.as_tuple()],
        "smooth_mode": smooth,
        "translucent": translucent,
        "fill": bool(t.fill) and bool(fill),
        "color": [float(x) for x in front[0]],
        "color2": None if back is None else [float(x) for x in back[0]],
        "col_mesh": None,
        "normals": None,
        "colors": None,
        "colors2": None,
    }
    wire_src = col_mesh if col_mesh is not None else t.col_mesh
    if not spec["fill"] or t.col_mesh is not None:
        c = to_rgba("black" if wire_src is None and not spec["fill"] else
                    (wire_src if wire_src is not None else t.color[:1]), "col_mesh")  # fmt: skip
        spec["col_mesh"] = [float(x) for x in c[0]]
    model = view.to_model(v)
    if split:
        spec["positions"] = np.ascontiguousarray(model[f].reshape(-1, 3))
        spec["indices"] = None
    else:
        spec["positions"] = model
        spec["indices"] = np.ascontiguousarray(f, dtype=np.uint32)
    if smooth >= 1:
        nd = np.asarray(t.normals, dtype=np.float64)
        if smooth == 1:
            # misc3d's smooth 1: each face lit with the mean of its vertices' (view) normals.
            nv = nd @ view.nrm_view.T
            nv /= np.maximum(np.linalg.norm(nv, axis=1, keepdims=True), 1e-300)
            fm = nv[f].sum(axis=1)
            fm /= np.maximum(np.linalg.norm(fm, axis=1, keepdims=True), 1e-300)
            # back to model space (the shader applies K^-T)
            nm = fm @ view.K[:3, :3]
            spec["normals"] = np.ascontiguousarray(np.repeat(nm, 3, axis=0), dtype=np.float32)
        else:
            spec["normals"] = np.ascontiguousarray(nd, dtype=np.float32)
    if per_face:
        fr = np.broadcast_to(front, (n, 4))
        bk = None if back is None else np.broadcast_to(back, (n, 4))
        if split:
            spec["colors"] = np.ascontiguousarray(np.repeat(_u8(fr), 3, axis=0))
            if bk is not None:
                spec["colors2"] = np.ascontiguousarray(np.repeat(_u8(bk), 3, axis=0))
        else:
            # smooth >= 2: vertex colours, the mean over the faces around (as misc3d smooths).
            def vmean(c: NDArray[np.float64]) -> NDArray[np.uint8]:
                s = np.zeros((len(v), 4))
                cnt = np.zeros(len(v))
                q = np.concatenate([_u8(c[:, :3]).astype(np.float64), c[:, 3:]], axis=1)
                for k in range(3):
                    np.add.at(s, f[:, k], q)
                    np.add.at(cnt, f[:, k], 1.0)
                s /= np.maximum(cnt, 1)[:, None]
                s[:, 3] *= 255.0
                return np.floor(np.clip(s, 0, 255) + 0.5).astype(np.uint8)

            spec["colors"] = vmean(np.asarray(fr))
            if bk is not None:
                spec["colors2"] = vmean(np.asarray(bk))
    elif back is not None and spec["colors"] is None:
        pass  # one back colour: a constant in the spec
    for key in ("positions", "indices", "normals", "colors", "colors2"):
        if spec[key] is not None:
            _check_size(spec[key], f"mesh {index}'s {key}")
    return spec, notes


def points_spec(p: Points3D, view: View, index: int) -> tuple[dict[str, Any], list[str]]:
    """One point set for the browser; returns the spec and any warnings."""
    notes: list[str] = []
    pos = p.positions
    ok = np.isfinite(pos).all(axis=1)
    rgba = _rgba(p.colors, p.alphas, len(pos))
    if not ok.all():
        notes.append(
            f"scene: point set {index} has {int((~ok).sum())} points that are not finite; "
            "they are left out"
        )
        pos = pos[ok]
        if len(rgba) > 1:
            rgba = rgba[ok]
    spec: dict[str, Any] = {
        "index": index,
        "positions": view.to_model(pos),
        "color": [float(x) for x in rgba[0]],
        "colors": None if len(rgba) == 1 else np.ascontiguousarray(_u8(rgba)),
        "radius_view": float(p.radius) * view.lin_scale,
        "sprites": bool(p.sprites),
        "translucent": bool((rgba[:, 3] < 1).any()),
    }
    _check_size(spec["positions"], f"point set {index}'s positions")
    return spec, notes


def scene_spec(
    scene: Any,
    light: ArrayLike = (0, 0, 1),
    screen: Any = None,
    scale: bool = True,
    r_mat: ArrayLike | None = None,
    perspective: bool = False,
    distance: float | None = None,
    fill: bool = True,
    xlim: ArrayLike | None = None,
    ylim: ArrayLike | None = None,
    zlim: ArrayLike | None = None,
    aspect: ArrayLike = (1, 1),
    col_mesh: Any = None,
    col_bg: Any = "white",
    depth: float = 0,
    bbox: bool = False,
    lighting: Callable[..., Any] | None = None,
    height: int = 400,
    **ignored: Any,
) -> tuple[dict[str, Any], View]:
    """The browser spec of ``scene`` drawn with draw_scene's arguments, and its :class:`View`.

    Raises
    ------
    ValueError
        The scene has nothing to draw, a buffer is over :data:`MAX_BUFFER_BYTES`, or an
        argument is out of range (the message names it).
    TypeError
        ``scene`` is not a scene, or an argument of the wrong type.
    """
    objects = scene_list(scene)
    if lighting is not None and lighting is not phong_lighting:
        raise ValueError(
            "lighting: the browser viewer lights with phong_lighting only (misc3d's default); "
            "use draw_scene(..., engine='standard') for other lighting functions"
        )
    n_tri = sum(len(o) for o in objects if isinstance(o, Triangles3D))
    n_pts = sum(len(o) for o in objects if isinstance(o, Points3D))
    if n_tri == 0 and n_pts == 0:
        raise ValueError(
            "scene: nothing to draw: the scene has no triangles and no points "
            f"({len(objects)} objects, all empty)"
        )
    va = check_view(
        light=light, screen=screen, scale=scale, r_mat=r_mat, perspective=perspective,
        distance=distance, fill=fill, xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect,
        depth=depth,
    )  # fmt: skip
    dep, fill = va.depth, va.fill
    if isinstance(height, bool) or not isinstance(height, (int, np.integer)) or not (
        16 <= height <= 16384
    ):
        raise ValueError(f"height: expected a number of pixels in [16, 16384], got {height!r}")
    view = View(objects, va)
    bg = np.asarray([one_color("white" if col_bg in (None, "transparent") else col_bg, "col_bg")])
    if not isinstance(bbox, (bool, np.bool_)):
        raise TypeError(f"bbox: expected True or False, got {bbox!r}")
    spec, notes = parts_spec(objects, view, fill=bool(fill), col_mesh=col_mesh)
    spec.update(
        version=1,
        view={
            "matrix": [float(x) for x in view.K.ravel()],
            "distance": view.distance,
            "range": list(view.range),
            "zr": view.depth_range(),
        },
        light=view.light,
        background=[float(x) for x in bg[0]],
        depth=dep,
        box_corners=view.corners().tolist(),
        bbox=_bbox_spec(view, bg[0]) if bbox else None,
        height=int(height),
    )
    for w in notes:
        warnings.warn(w, RuntimeWarning, stacklevel=3)
    return spec, view


def parts_spec(
    objects: list[Any], view: View, fill: bool = True, col_mesh: Any = None, start: int = 0
) -> tuple[dict[str, Any], list[str]]:
    """The ``meshes`` and ``points`` of the spec for ``objects`` in ``view``."""
    meshes, points, notes = [], [], []
    for i, o in enumerate(objects):
        if isinstance(o, Triangles3D):
            if len(o) == 0:
                continue
            s, w = mesh_spec(o, view, start + i, fill=fill, col_mesh=col_mesh)
            meshes.append(s)
        else:
            if len(o) == 0:
                continue
            s, w = points_spec(o, view, start + i)
            points.append(s)
        notes.extend(w)
    return {"meshes": meshes, "points": points, "warnings": notes}, notes


def _bbox_spec(view: View, bg: NDArray[np.float64]) -> dict[str, Any]:
    dark = float(np.dot(bg[:3], [0.299, 0.587, 0.114])) < 0.5
    ticks = []
    for k in range(3):
        t = _pretty(float(view.lo[k]), float(view.hi[k]))
        ticks.append(
            [[float((x - view.center[k]) * view.factor), f"{x:g}"] for x in t]
        )
    return {
        "box": [[float((view.lo[k] - view.center[k]) * view.factor),
                 float((view.hi[k] - view.center[k]) * view.factor)] for k in range(3)],
        "ticks": ticks,
        "labels": ["x", "y", "z"],
        "color": [1.0, 1.0, 1.0, 1.0] if dark else [0.0, 0.0, 0.0, 1.0],
    }  # fmt: skip
