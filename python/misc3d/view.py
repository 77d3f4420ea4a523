"""The interactive viewer: ``engine="view"`` (misc3d's ``"rgl"``) and the ``misc3d-view`` script.

Each window is a separate process (``python -m misc3d.view --serve``, which runs the Rust viewer
of the extension module) fed with scenes over a pipe, so the prompt stays free and closing a
window never affects Python. A :class:`Viewer` is the handle of one such process.

Environment: ``MISC3D_VIEW=offscreen`` runs the viewer headless (screenshots work, nothing is
shown); ``MISC3D_VIEW_TIMEOUT`` is the reply timeout in seconds (default 120).
"""

from __future__ import annotations

import atexit
import os
import select
import struct
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import IO, Any

import numpy as np

from . import _engines
from . import _misc3d as _native
from ._camera import (
    DEFAULT_SCREEN,
    ViewArgs,
    as_light,
    as_polynum,
    as_screen,
    as_size,
    as_unit,
    check_view,
    mesh_dict,
    one_color,
    points_dict,
)
from ._image import Image
from ._lighting import lit_colors, phong_lighting
from ._limits import check_output
from ._parts import scene_list
from ._scene import Material, Points3D, Triangles3D

__all__ = [
    "SoftwareViewer",
    "Viewer",
    "ViewerError",
    "draw_scene_view",
    "slices3d_view",
    "show",
    "main",
]

_OPEN: list[Viewer] = []


class ViewerError(RuntimeError):
    """The viewer process failed, was closed, or did not answer in time."""


def _timeout() -> float:
    try:
        return float(os.environ.get("MISC3D_VIEW_TIMEOUT", "120"))
    except ValueError:
        return 120.0


def _f32(a: Any) -> bytes:
    return np.ascontiguousarray(a, dtype="<f4").tobytes()


def _encode_scene(
    scene: Any,
    add: bool,
    background: tuple[float, float, float, float],
    light: tuple[float, float, float, float],
    bbox: bool,
    screen: list[tuple[str, float]],
    scale: bool,
    distance: float = 0.0,
    depth: float = 0.0,
) -> bytes:
    """The ``SCENE`` request (opcode 1) of the pipe protocol: the byte layout is documented,
    and decoded, in ``crates/misc3d-view/src/protocol.rs``; this is its only encoder."""
    items = scene_list(scene)
    meshes = [o for o in items if isinstance(o, Triangles3D)]
    points = [o for o in items if isinstance(o, Points3D)]
    out = [
        struct.pack(
            "<BB4f4fBBI", 1, int(add), *background, *light, int(bbox), int(scale), len(screen)
        )
    ]
    for axis, angle in screen:
        out.append(struct.pack("<Bf", "xyz".index(axis), angle))
    out.append(struct.pack("<2f", distance, depth))
    out.append(struct.pack("<I", len(meshes)))
    for m in meshes:
        v = np.asarray(m.vertices)
        f = np.asarray(m.faces)
        smooth = int(m.smooth)
        normals = np.asarray(m.normals) if smooth > 0 else None
        color = np.asarray(m.color)
        color2 = np.zeros((0, 4)) if m.color2 is None else np.asarray(m.color2)
        alpha = np.asarray(m.alpha)
        col_mesh = None if m.col_mesh is None else np.asarray(m.col_mesh)[0]
        mat = m.material
        out.append(
            struct.pack(
                "<IIBIIIBBI5f",
                len(v),
                len(f),
                int(normals is not None),
                len(color),
                len(color2),
                len(alpha),
                int(col_mesh is not None),
                int(bool(m.fill)),
                smooth,
                mat.ambient,
                mat.diffuse,
                mat.specular,
                mat.exponent,
                mat.sr,
            )
        )
        out.append(_f32(v))
        if normals is not None:
            out.append(_f32(normals))
        out.append(np.ascontiguousarray(f, dtype="<u4").tobytes())
        out += [_f32(color), _f32(color2), _f32(alpha)]
        if col_mesh is not None:
            out.append(_f32(col_mesh))
    out.append(struct.pack("<I", len(points)))
    for p in points:
        out.append(
            struct.pack(
                "<IIIfB", len(p.positions), len(p.colors), len(p.alphas), p.radius, int(p.sprites)
            )
        )
        out += [_f32(p.positions), _f32(p.colors), _f32(p.alphas)]
    return b"".join(out)


def _frames(a: Any) -> tuple[Any, int, bool]:
    arr = np.asarray(a)
    if arr.ndim == 4:
        return np.ascontiguousarray(np.moveaxis(arr, 3, 0), dtype="<f4"), arr.shape[3], True
    return np.ascontiguousarray(arr, dtype="<f4"), 1, False


def _encode_slices(a1: Any, a2: Any, index: Any, opts: dict[str, Any]) -> bytes:
    """The ``SLICES`` request (opcode 5) of slices3d's checked volumes and options (layout and
    decoder: ``crates/misc3d-view/src/protocol.rs``; this is its only encoder)."""
    d1, f1, four1 = _frames(a1)
    nx, ny, nz = np.asarray(a1).shape[:3]
    out = [struct.pack("<BIIIIB", 5, nx, ny, nz, f1, int(four1)), d1.tobytes()]
    if a2 is None:
        out.append(b"\x00")
    else:
        d2, f2, four2 = _frames(a2)
        out += [struct.pack("<BIB", 1, f2, int(four2)), d2.tobytes()]

    def scale(col: Any, lim: Any) -> bytes:
        c = np.asarray(col, dtype="<f4").reshape(-1, 4)
        return struct.pack("<I", len(c)) + c.tobytes() + struct.pack("<2d", *lim)

    out.append(scale(opts["col1"], opts["rlim1"]))
    if opts.get("col2") is not None and opts.get("rlim2") is not None:
        out += [b"\x01", scale(opts["col2"], opts["rlim2"])]
    else:
        out.append(b"\x00")
    idx = [int(i) for i in index] + [0] * (4 - len(index))
    out.append(
        struct.pack(
            "<fB4f3fI4I",
            float(opts.get("alpha", 1.0)),
            int(bool(opts.get("cross", True))),
            *[float(x) for x in opts.get("bg", (1, 1, 1, 1))],
            *[float(x) for x in opts.get("spacing", (1, 1, 1))],
            int(opts.get("width", 640)),
            *idx[:4],
        )
    )
    for text in (str(opts.get("main", "")), str(opts.get("layout", "counterclockwise"))):
        b = text.encode()
        out += [struct.pack("<I", len(b)), b]
    return b"".join(out)


class Viewer:
    """Handle of one viewer window (a separate process).

    Created by :func:`draw_scene_view` (``draw_scene(..., engine="view")``, ``contour3d(...,
    engine="view")``); not meant to be constructed directly.

    Parameters
    ----------
    offscreen : bool, optional
        Run headless (default: ``MISC3D_VIEW=offscreen``).
    size : (int, int), optional
        The window's drawing area, width and height in pixels (default 800 x 800).

    Examples
    --------
    >>> import misc3d
    >>> v = misc3d.draw_scene_view(misc3d.datasets.teapot())  # a window, or headless
    >>> v = v.add(misc3d.scale_triangles(misc3d.datasets.teapot(color="blue"), 0.5))
    >>> import tempfile, pathlib
    >>> shot = v.screenshot(pathlib.Path(tempfile.mkdtemp()) / "shot.png", 160, 120)
    >>> shot.exists()
    True
    >>> v.close()
    """

    def __init__(self, offscreen: bool | None = None, size: tuple[int, int] | None = None) -> None:
        self.offscreen = _engines.offscreen() if offscreen is None else bool(offscreen)
        cmd = [sys.executable, "-m", "misc3d.view", "--serve"]
        if self.offscreen:
            cmd.append("--offscreen")
        if size is not None:
            cmd += ["--size", f"{int(size[0])}x{int(size[1])}"]
        self._stderr: IO[bytes] = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr
        )
        self._closed = False
        _OPEN.append(self)

    @property
    def pid(self) -> int:
        """Process id of the viewer."""
        return self._proc.pid

    def is_open(self) -> bool:
        """Whether the window (process) is still running."""
        return not self._closed and self._proc.poll() is None

    def _stderr_text(self) -> str:
        try:
            self._stderr.seek(0)
            return self._stderr.read().decode(errors="replace").strip()[-2000:]
        except (OSError, ValueError):
            return ""

    def _fail(self, what: str) -> ViewerError:
        code = self._proc.poll()
        msg = f"viewer {what}"
        if code is not None:
            msg += f" (process exited with code {code})"
        err = self._stderr_text()
        if err:
            msg += f":\n{err}"
        return ViewerError(msg)

    def _request(self, payload: bytes, timeout: float | None = None) -> str:
        if self._closed:
            raise ViewerError("viewer was closed")
        if self._proc.poll() is not None:
            raise self._fail("is not running (window closed?)")
        stdin, stdout = self._proc.stdin, self._proc.stdout
        assert stdin is not None and stdout is not None
        try:
            stdin.write(struct.pack("<I", len(payload)) + payload)
            stdin.flush()
        except (BrokenPipeError, OSError):
            raise self._fail("is not running (window closed?)") from None
        head = self._read(stdout, 4, timeout)
        (n,) = struct.unpack("<I", head)
        body = self._read(stdout, n, timeout)
        text = body[1:].decode(errors="replace")
        if body[:1] != b"\x00":
            raise ViewerError(text)
        return text

    def _read(self, f: IO[bytes], n: int, timeout: float | None) -> bytes:
        limit = _timeout() if timeout is None else timeout
        buf = b""
        fd = f.fileno()
        while len(buf) < n:
            ready, _, _ = select.select([fd], [], [], limit)
            if not ready:
                raise self._fail(f"did not answer within {limit:g} s")
            chunk = os.read(fd, n - len(buf))
            if not chunk:
                raise self._fail("closed the connection")
            buf += chunk
        return buf

    def show_scene(
        self,
        scene: Any,
        add: bool = False,
        col_bg: Any = "white",
        light: Any = (0, 0, 1),
        bbox: bool = False,
        screen: Any = None,
        scale: bool = True,
        distance: float = 0.0,
        depth: float = 0.0,
    ) -> Viewer:
        """Shows ``scene`` (replacing the current one, or added to it with ``add=True``).

        ``screen``, ``scale`` and ``distance`` (perspective, 0 = orthographic) set the first
        camera as in ``draw_scene`` (default ``{"z": 40, "x": -60}``, ``True``, 0); ``depth``
        is draw_scene's depth cueing (0 = off)."""
        bg = one_color("white" if col_bg in (None, "transparent") else col_bg, "col_bg")
        li = as_light(light)
        if len(li) == 3:
            li.append(1.0)
        payload = _encode_scene(
            scene,
            add,
            (bg[0], bg[1], bg[2], bg[3]),
            (li[0], li[1], li[2], li[3]),
            bool(bbox),
            as_screen(DEFAULT_SCREEN if screen is None else screen),
            bool(scale),
            as_unit("distance", distance),
            as_unit("depth", depth),
        )
        self._request(payload)
        return self

    def show_slices(self, a1: Any, a2: Any, index: Any, opts: dict[str, Any]) -> Viewer:
        """Shows slices3d's panel of ``a1`` (overlay ``a2``) in this window."""
        payload = _encode_slices(a1, a2, index, opts)
        self._request(payload)
        return self

    def add(self, scene: Any) -> Viewer:
        """Adds ``scene`` (meshes and points) to this window."""
        return self.show_scene(scene, add=True)

    def screenshot(self, path: str | os.PathLike[str], width: int = 800, height: int = 800) -> Path:
        """Renders the current view at ``width`` x ``height`` into ``path``.

        The suffix names the type: ``.png``, or ``.jpg``/``.jpeg`` (composited over white);
        another is refused before anything is rendered. The file is written whole or not at
        all (a temporary file beside it, renamed into place).
        """
        p = Path(path).resolve()
        if p.suffix.lower() not in (".png", ".jpg", ".jpeg"):
            raise ValueError(
                f"path: unsupported picture type {p.suffix!r}; expected '.png', '.jpg' or '.jpeg'"
            )
        if not (0 < int(width) <= 16384 and 0 < int(height) <= 16384):
            raise ValueError(f"width, height: must lie in 1..16384, got {width}x{height}")
        # (the picture read back from the GPU and its encoding)
        check_output("width, height", 8.0 * int(width) * int(height), f"a {width}x{height} screenshot")
        self._request(struct.pack("<BII", 2, int(width), int(height)) + str(p).encode())
        return p

    def info(self) -> str:
        """The GPU adapter the viewer uses (name, backend, device type)."""
        return self._request(b"\x04")

    def close(self, timeout: float = 10.0) -> None:
        """Closes the window and waits for its process to end (no zombie remains)."""
        if not self._closed and self._proc.poll() is None:
            try:
                self._request(b"\x03", timeout=timeout)
            except ViewerError:
                pass
        self._closed = True
        for f in (self._proc.stdin, self._proc.stdout):
            try:
                if f is not None:
                    f.close()
            except OSError:
                pass
        try:
            self._proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._stderr.close()
        if self in _OPEN:
            _OPEN.remove(self)

    def wait(self) -> None:
        """Blocks until the user closes the window."""
        self._proc.wait()
        self.close()

    def __repr__(self) -> str:
        state = "open" if self.is_open() else "closed"
        kind = "offscreen " if self.offscreen else ""
        return f"<misc3d Viewer {kind}pid={self._proc.pid} {state}>"


def _standard(scene: Any, **args: Any) -> Image:
    img = _engines.render(scene, "standard", **args)
    assert isinstance(img, Image)
    return img


class SoftwareViewer(Viewer):
    """What ``engine="view"`` returns where no window can be opened: a :class:`Viewer` whose
    pictures come from the software renderer (``engine="standard"``), so that code written
    for the viewer keeps working headless: ``add`` draws more objects into the same
    picture, ``screenshot`` saves it (at any size), ``close`` ends it. In a notebook
    it shows as the picture; ``image`` is the :class:`~misc3d.Image` itself and
    ``np.asarray(viewer)`` its RGBA pixels.

    Parameters
    ----------
    scene : Triangles3D, Points3D or list of them
        The first objects.
    args : dict
        :func:`draw_scene`'s arguments (``width`` and ``height`` set the picture's size).
    """

    def __init__(self, scene: Any, args: dict[str, Any]) -> None:  # noqa: D107
        self.offscreen = True
        self._closed = False
        self._args: dict[str, Any] = {
            k: v for k, v in args.items() if k not in ("add", "engine", "file")
        }
        self._scenes: list[Any] = [scene]
        self.image = _standard(scene, **self._args)
        _OPEN.append(self)

    @property
    def pid(self) -> int:
        """0: no process draws this picture."""
        return 0

    def is_open(self) -> bool:
        """Whether :meth:`close` has not been called."""
        return not self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise ViewerError("viewer was closed")

    def show_scene(self, scene: Any, add: bool = False, **opts: Any) -> Viewer:  # type: ignore[override]
        """Draws ``scene`` (replacing the picture, or into it with ``add=True``)."""
        self._check_open()
        args = dict(self._args)
        args.update(opts)
        if add:
            self._scenes.append(scene)
            self.image = _standard(scene, add=self.image)
        else:
            self._scenes = [scene]
            self._args = args
            self.image = _standard(scene, **args)
        return self

    def add(self, scene: Any) -> Viewer:
        """Draws ``scene`` into the picture (with correct occlusion)."""
        return self.show_scene(scene, add=True)

    def screenshot(self, path: str | os.PathLike[str], width: int = 800, height: int = 800) -> Path:
        """Draws everything shown so far at ``width`` x ``height`` into the PNG ``path``."""
        self._check_open()
        p = Path(path).resolve()
        if p.suffix.lower() != ".png":
            raise ValueError(f"path: unsupported file type {p.suffix!r}; expected '.png'")
        args = dict(self._args, width=width, height=height)
        _standard(self._scenes, **args).save(p)
        return p

    def info(self) -> str:
        """Says that the software renderer draws (no GPU adapter is used)."""
        return "misc3d software renderer (no display; engine='standard')"

    def close(self, timeout: float = 10.0) -> None:
        """Ends the viewer (there is no window to close)."""
        self._closed = True
        if self in _OPEN:
            _OPEN.remove(self)

    def wait(self) -> None:
        """Returns at once (no window waits for the user)."""
        self.close()

    def _repr_png_(self) -> bytes:
        return self.image.png_bytes()

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> Any:
        return self.image.__array__(dtype, copy)

    def __repr__(self) -> str:
        state = "open" if self.is_open() else "closed"
        return f"<misc3d SoftwareViewer {self.image.width}x{self.image.height} {state}>"


def _last_open() -> Viewer | None:
    for v in reversed(_OPEN):
        if v.is_open():
            return v
    return None


def _view_transform(scene: Any, va: ViewArgs) -> tuple[Any, Any]:
    """The standard engine's data-to-view matrix for the checked view arguments ``va``
    (misc3d's ``makeViewTransform``: limits, aspect, ``r_mat``, then ``screen``) and the
    corners of the box the picture is framed on, in view coordinates."""
    items = scene_list(scene)
    meshes = [o for o in items if isinstance(o, Triangles3D)]
    points = [o for o in items if isinstance(o, Points3D)]
    asp, lims = va.aspect, va.lims
    rm = np.eye(4) if va.r_mat is None else va.r_mat
    prep = _native.render_prepare(
        [mesh_dict(m) for m in meshes],
        [points_dict(p) for p in points],
        lims,
        va.screen,
        va.scale,
        (float(asp[0]), float(asp[1])),
        np.ascontiguousarray(rm, dtype=np.float64),
        False,
        0.0,
    )
    view = np.asarray(prep.view_matrix(), dtype=np.float64)
    # the box: the limits where given, else the data's range (over the vertices faces use)
    pts = [np.asarray(m.vertices, dtype=np.float64)[np.unique(m.faces)] for m in meshes]
    pts += [np.asarray(p.positions, dtype=np.float64) for p in points]
    allp = np.concatenate(pts) if pts else np.zeros((0, 3))
    lo = allp.min(axis=0) if len(allp) else np.full(3, -1.0)
    hi = allp.max(axis=0) if len(allp) else np.full(3, 1.0)
    for k, lim in enumerate(lims):
        if lim is not None:
            lo[k], hi[k] = lim
    corners = np.array(
        [[(lo, hi)[i & 1][0], (lo, hi)[(i >> 1) & 1][1], (lo, hi)[(i >> 2) & 1][2]] for i in range(8)]
    )
    return view, _apply(view, corners)


def _apply(m: Any, v: Any) -> Any:
    """Points ``v`` (n, 3) through the 4x4 homogeneous matrix ``m``."""
    v = np.asarray(v, dtype=np.float64)
    h = v @ m[:3, :3].T + m[:3, 3]
    w = v @ m[3, :3] + m[3, 3]
    return h / w[:, None]


def _in_view_space(scene: Any, view: Any, corners: Any) -> list[Any]:
    """The scene with its coordinates mapped into the standard engine's view space, and a
    mesh of eight zero-area triangles at the box's corners (they draw nothing; they make the
    viewer frame the box as the standard engine does)."""
    out: list[Any] = []
    nmat = np.linalg.inv(view[:3, :3]).T
    for o in scene_list(scene):
        if isinstance(o, Triangles3D):
            v = _apply(view, o.vertices)
            n = None
            if o.smooth > 0:
                n = np.asarray(o.normals, dtype=np.float64) @ nmat.T
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            out.append(o._with(vertices=np.ascontiguousarray(v), normals=n))
        elif isinstance(o, Points3D):
            out.append(Points3D(_apply(view, o.positions), o.colors, o.alphas, o.radius, o.sprites))
    frame = Triangles3D(corners, np.repeat(np.arange(8, dtype=np.int32)[:, None], 3, axis=1))
    out.append(frame.update(alpha=0.0))
    return out


def _bake_lighting(scene: Any, lighting: Any, light: Any, view: Any) -> list[Any]:
    """The scene with every mesh's colours lit by ``lighting`` once, on the CPU, per triangle
    in view space (as the standard engine does), and a material that shows them unchanged."""
    lt = np.asarray(as_light(light))
    flat = Material(1.0, 0.0, 0.0, 1.0, 0.0, "baked")
    out: list[Any] = []
    for o in scene_list(scene):
        if not isinstance(o, Triangles3D):
            out.append(o)
            continue
        v = _apply(view, o.vertices)
        f = np.asarray(o.faces)
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        n = np.cross(b - a, c - b)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        res = lighting(n, np.array([0.0, 0.0, 1.0]), lt, o.color, o.color2, o.alpha, o.material)
        arr = lit_colors(res, len(f))
        out.append(
            o.update(color=arr, color2=arr, alpha=1.0, material=flat, smooth=0)
        )
    return out


@_engines.provides("scene", "view")
def draw_scene_view(
    scene: Any,
    add: bool | Viewer = False,
    light: Any = (0, 0, 1),
    col_bg: Any = "white",
    fill: bool = True,
    col_mesh: Any = None,
    bbox: bool = False,
    screen: Any = None,
    scale: bool = True,
    perspective: bool = False,
    distance: float | None = None,
    depth: float = 0,
    r_mat: Any = None,
    xlim: Any = None,
    ylim: Any = None,
    zlim: Any = None,
    aspect: Any = (1, 1),
    polynum: int = 100,
    lighting: Any = None,
    width: int = 800,
    height: int = 800,
    file: str | os.PathLike[str] | None = None,
) -> Viewer:
    """``draw_scene(..., engine="view")``: shows ``scene`` in a viewer window.

    Parameters
    ----------
    scene : Triangles3D, Points3D or list of them
        What to draw.
    add : bool or Viewer
        Add to the last open window (True) or to the given one.
    light : sequence of 3 or 4 float
        Light direction in view coordinates (follows the camera), optional intensity.
    col_bg : colour
        Background (``"transparent"`` draws white).
    fill : bool
        ``False`` draws every mesh as a wire frame in ``col_mesh`` (default black).
    col_mesh : colour, optional
        Edge colour for ``fill=False``.
    bbox : bool
        Show the bounding box with axis ticks.
    screen : dict or sequence of (str, float), optional
        misc3d's rotations of the first camera (default ``{"z": 40, "x": -60}``).
    scale : bool
        Scale each axis to the same length (True) or keep the aspect ratios.
    perspective : bool
        Perspective view; ``distance`` then defaults to 0.2.
    distance : float in [0, 1], optional
        Amount of perspective (misc3d's: the eye sits at ``1 / distance``; 0 = orthographic).
    depth : float in [0, 1]
        Depth cueing: triangles fade towards the background with depth (0 = off).
    r_mat, xlim, ylim, zlim, aspect
        As in :func:`draw_scene`: the first view is the standard engine's (the scene is sent
        in the standard engine's view coordinates, framed on the box of the limits, so the
        window starts with the picture ``engine="standard"`` draws; nothing is clipped).
        With any of them, ``bbox`` ticks show view coordinates.
    polynum : int
        Checked, no effect (as in :func:`draw_scene`).
    lighting : callable, optional
        :func:`phong_lighting` (the default; the viewer lights on the GPU and the light
        follows the camera). Any other lighting function (:func:`persp_lighting` included) is
        evaluated once on the CPU, per triangle, for the first view as the standard engine
        does; the window then shows those colours unchanged as it turns.
    width, height : int
        Size of a new window (and of the screenshot ``file``).
    file : str or path, optional
        Save a screenshot of the first view (``.png``).

    Returns
    -------
    Viewer, SceneWidget or SoftwareViewer
        The window's handle. Where no display can be opened (and ``MISC3D_VIEW`` is not
        ``offscreen``): in a Jupyter kernel with anywidget installed the notebook widget
        (:func:`misc3d.widget`), otherwise a warning and a :class:`SoftwareViewer`: the same
        methods (``add``, ``screenshot``, ``close``), drawn by the software renderer.

    Examples
    --------
    >>> import numpy as np
    >>> import misc3d
    >>> x = np.linspace(-2, 2, 20)
    >>> ball = misc3d.contour3d(lambda x, y, z: x**2 + y**2 + z**2, 4, x, x, x, engine="none")
    >>> v = misc3d.draw_scene_view(ball, screen={"x": 290, "y": -20})
    >>> v.is_open()
    True
    >>> v.close()
    """
    w = as_size(width, "width")
    h = as_size(height, "height")
    va = check_view(
        light=light, screen=screen, scale=scale, r_mat=r_mat, perspective=perspective,
        distance=distance, fill=fill, xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect,
        depth=depth,
    )  # fmt: skip
    as_polynum(polynum)
    if lighting is not None and not callable(lighting):
        raise TypeError(f"lighting: expected a lighting function, got {type(lighting).__name__}")
    if file is not None:
        suffix = os.path.splitext(os.fspath(file))[1].lower()
        if suffix != ".png":
            raise ValueError(
                f"file: unsupported file type {suffix!r} for the viewer; expected '.png' "
                "(engine='standard' also writes '.svg')"
            )
    why = _engines.viewer_unavailable()
    if why is not None:
        if _engines.viewer_fallback("the scene is", why) == "notebook":
            # In a notebook on a machine without a display: the notebook widget.
            return _engines.render(  # type: ignore[no-any-return]
                scene, "notebook", add=add, light=light, col_bg=col_bg, fill=fill,
                col_mesh=col_mesh, bbox=bbox, screen=screen, scale=scale,
                perspective=perspective, distance=distance, depth=depth, r_mat=r_mat,
                xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect,
            )  # fmt: skip
        if isinstance(add, SoftwareViewer):
            return add.add(scene)
        if add and not isinstance(add, Viewer):
            last = _last_open()
            if isinstance(last, SoftwareViewer):
                return last.add(scene)
        std_args: dict[str, Any] = dict(
            light=light, col_bg=col_bg, fill=fill, col_mesh=col_mesh, screen=screen,
            scale=scale, perspective=perspective, distance=distance, depth=depth, r_mat=r_mat,
            xlim=xlim, ylim=ylim, zlim=zlim, aspect=aspect, polynum=polynum, lighting=lighting,
            width=w, height=h,
        )  # fmt: skip
        sv = SoftwareViewer(scene, std_args)
        if file is not None:
            sv.screenshot(file, w, h)
        return sv
    custom_light = lighting is not None and lighting is not phong_lighting
    moved = r_mat is not None or any(lim is not None for lim in (xlim, ylim, zlim)) or (
        tuple(np.asarray(aspect, dtype=np.float64).ravel()) != (1.0, 1.0)
    )
    if moved or custom_light:
        view, corners = _view_transform(scene, va)
        if custom_light:
            scene = _bake_lighting(scene, lighting, light, view)
        if moved:
            scene = _in_view_space(scene, view, corners)
            screen, scale = [], False
    if not fill:
        scene = _as_wire(scene, "black" if col_mesh is None else col_mesh)
    opts: dict[str, Any] = dict(
        col_bg=col_bg, light=light, bbox=bbox, screen=screen, scale=scale,
        distance=va.default_distance(), depth=va.depth,
    )  # fmt: skip
    if isinstance(add, Viewer):
        v = add.show_scene(scene, add=True, **opts)
    elif add and _last_open() is not None:
        last = _last_open()
        assert last is not None
        v = last.show_scene(scene, add=True, **opts)
    else:
        v = Viewer(size=(w, h))
        try:
            v.show_scene(scene, **opts)
        except Exception:
            v.close()
            raise
    if file is not None:
        v.screenshot(file, w, h)
    return v


@_engines.provides("slices", "view")
def _slices_window(a1: Any, a2: Any, index: Any, opts: dict[str, Any]) -> Viewer:
    """A viewer window (its own process, fed over the pipe as every scene) showing slices3d's
    panel of the checked volumes ``a1`` (overlay ``a2``); sized for the panel as
    ``misc3d-view --slices`` sizes its window."""
    side = min(int(opts.get("width", 800)), 8192) + 40  # (the panel is at most 8192 wide)
    v = Viewer(size=(side, int(side * 1.2)))
    try:
        return v.show_slices(a1, a2, index, opts)
    except Exception:
        v.close()
        raise


def slices3d_view(a1: Any, a2: Any = None, index: Any = (0, 0, 0, 0), **opts: Any) -> Viewer:
    """slices3d's interactive panel in a viewer window (what :func:`misc3d.slices3d` opens
    with ``engine="view"``); ``opts`` are slices3d's checked options.

    Raises
    ------
    RuntimeError
        Where no window can be opened (no viewer built, or no display and no
        ``MISC3D_VIEW=offscreen``).
    """
    why = _engines.viewer_unavailable()
    if why is not None:
        raise RuntimeError(why)
    return _slices_window(a1, a2, index, opts)


def _as_wire(scene: Any, col_mesh: Any) -> list[Any]:
    return [
        o.update(fill=False, col_mesh=col_mesh) if isinstance(o, Triangles3D) else o
        for o in scene_list(scene)
    ]


def show() -> None:
    """Blocks until every viewer window is closed, slices3d's windows included (returns at
    once for offscreen viewers).

    Examples
    --------
    In a script, keep the windows until the user closes them:

    >>> import misc3d
    >>> v = misc3d.draw_scene_view(misc3d.datasets.teapot())
    >>> v.close()
    >>> misc3d.show()  # returns once every window is closed
    """
    for v in list(_OPEN):
        if v.offscreen:
            continue
        v.wait()


@atexit.register
def _close_all() -> None:
    # windows close with Python (like rgl's): `show()` keeps a script alive until they are closed
    for v in list(_OPEN):
        v.close()


def main(argv: list[str] | None = None) -> None:
    """The ``misc3d-view`` console script: the same code as the cargo binary."""
    args = sys.argv[1:] if argv is None else list(argv)
    if not getattr(_native, "HAS_VIEWER", False):
        raise SystemExit("misc3d-view: this build of misc3d has no viewer (feature 'view')")
    raise SystemExit(_native.view_main(args))


if __name__ == "__main__":
    main()
