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
import warnings
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = ["Viewer", "ViewerError", "draw_scene_view", "slices3d_view", "show", "main"]

_OPEN: list[Viewer] = []
_WARNED = False


class ViewerError(RuntimeError):
    """The viewer process failed, was closed, or did not answer in time."""


def _offscreen() -> bool:
    return os.environ.get("MISC3D_VIEW", "") == "offscreen"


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
    from ._points import Points3D
    from ._triangles import Triangles3D, scene_list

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
    """

    def __init__(self, offscreen: bool | None = None) -> None:
        self.offscreen = _offscreen() if offscreen is None else bool(offscreen)
        cmd = [sys.executable, "-m", "misc3d.view", "--serve"]
        if self.offscreen:
            cmd.append("--offscreen")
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
        from ._colors import to_rgba

        bg = to_rgba("white" if col_bg in (None, "transparent") else col_bg, "col_bg")[0]
        li = [float(x) for x in np.asarray(light, dtype=float).ravel()]
        if len(li) not in (3, 4):
            raise ValueError(f"light: expected 3 or 4 numbers, got {len(li)}")
        if len(li) == 3:
            li.append(1.0)
        payload = _encode_scene(
            scene,
            add,
            tuple(float(x) for x in bg),  # type: ignore[arg-type]
            tuple(li),  # type: ignore[arg-type]
            bool(bbox),
            _screen_list(screen),
            bool(scale),
            _distance(False, distance),
            _unit("depth", depth),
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
        from ._limits import check_output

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


def _screen_list(screen: Any) -> list[tuple[str, float]]:
    """misc3d's ``screen``: a dict or a sequence of ``(axis, degrees)`` pairs, in order."""
    if screen is None:
        return [("z", 40.0), ("x", -60.0)]
    items = list(screen.items()) if isinstance(screen, dict) else list(screen)
    out: list[tuple[str, float]] = []
    for it in items:
        try:
            axis, angle = it
        except (TypeError, ValueError):
            raise ValueError(f"screen: expected (axis, degrees) pairs, got {it!r}") from None
        if axis not in ("x", "y", "z"):
            raise ValueError(f"screen: axis must be 'x', 'y' or 'z', got {axis!r}")
        a = float(angle)
        if not np.isfinite(a):
            raise ValueError(f"screen: angles must be finite, got {angle!r}")
        out.append((axis, a))
    return out


def _last_open() -> Viewer | None:
    for v in reversed(_OPEN):
        if v.is_open():
            return v
    return None


def _unit(name: str, x: Any) -> float:
    """A number in [0, 1] for argument ``name``."""
    try:
        d = float(x)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a number in [0, 1], got {x!r}") from None
    if not 0 <= d <= 1:
        raise ValueError(f"{name}: must lie in [0, 1], got {x}")
    return d


def _distance(perspective: Any, distance: Any) -> float:
    """draw_scene's perspective ``distance``: given, else 0.2 with ``perspective``, else 0."""
    if not isinstance(perspective, (bool, np.bool_)):
        raise TypeError(f"perspective: expected True or False, got {perspective!r}")
    if distance is None:
        return 0.2 if perspective else 0.0
    return _unit("distance", distance)


_IGNORED = {
    "r_mat", "xlim", "ylim", "zlim", "aspect",
    "polynum", "lighting", "width", "height", "file", "newpage", "engine",
}  # fmt: skip


def draw_scene_view(
    scene: Any,
    add: Any = False,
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
    **kwargs: Any,
) -> Any:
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
    **kwargs
        Other ``draw_scene`` arguments are accepted; the viewer's camera starts at
        ``draw_scene``'s default view.

    Returns
    -------
    Viewer or Image
        The window's handle; where no display can be opened (and ``MISC3D_VIEW`` is not
        ``offscreen``) a warning and the software renderer's ``Image`` instead.
    """
    global _WARNED
    unknown = set(kwargs) - _IGNORED
    if unknown:
        raise TypeError(f"draw_scene_view: unexpected arguments {sorted(unknown)}")
    from . import _misc3d

    no_display = not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if not getattr(_misc3d, "HAS_VIEWER", False) or (no_display and not _offscreen()):
        if not _WARNED:
            why = "no display" if getattr(_misc3d, "HAS_VIEWER", False) else "no viewer built"
            warnings.warn(
                f'engine="view": {why}; drawing with engine="standard" instead '
                "(set MISC3D_VIEW=offscreen for headless viewer screenshots)",
                RuntimeWarning,
                stacklevel=2,
            )
            _WARNED = True
        from ._render import draw_scene

        extra = {k: v for k, v in kwargs.items() if k != "engine"}
        extra.update(perspective=perspective, distance=distance, depth=depth)
        if screen is not None:
            extra["screen"] = screen
        return draw_scene(
            scene, add=add, engine="standard", light=light, col_bg=col_bg, fill=fill,
            col_mesh=col_mesh, scale=scale, **extra,
        )  # fmt: skip
    if not fill:
        scene = _as_wire(scene, "black" if col_mesh is None else col_mesh)
    dist = _distance(perspective, distance)
    opts: dict[str, Any] = dict(
        col_bg=col_bg, light=light, bbox=bbox, screen=screen, scale=scale, distance=dist,
        depth=_unit("depth", depth),
    )  # fmt: skip
    if isinstance(add, Viewer):
        return add.show_scene(scene, add=True, **opts)
    if add:
        v = _last_open()
        if v is not None:
            return v.show_scene(scene, add=True, **opts)
    v = Viewer()
    try:
        return v.show_scene(scene, **opts)
    except Exception:
        v.close()
        raise


def slices3d_view(a1: Any, a2: Any = None, index: Any = (0, 0, 0, 0), **opts: Any) -> Viewer:
    """slices3d's interactive panel (called by :func:`misc3d.slices3d` with ``engine="view"``).

    Raises
    ------
    RuntimeError
        Where no display can be opened (the caller falls back to the standard engine).
    """
    from . import _misc3d

    if not getattr(_misc3d, "HAS_VIEWER", False):
        raise RuntimeError("this build has no viewer")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and not _offscreen():
        raise RuntimeError("no display")
    v = Viewer()
    try:
        return v.show_slices(a1, a2, index, opts)
    except Exception:
        v.close()
        raise


def _as_wire(scene: Any, col_mesh: Any) -> list[Any]:
    from ._triangles import Triangles3D, scene_list, update_triangles

    return [
        update_triangles(o, fill=False, col_mesh=col_mesh) if isinstance(o, Triangles3D) else o
        for o in scene_list(scene)
    ]


#: Other windows ``show()`` waits for (slices3d's windows register themselves here).
_OTHER_WINDOWS: list[Any] = []


def register_window(window: Any) -> None:
    """Makes :func:`show` wait for ``window`` too (anything with ``wait()`` and ``close()``)."""
    _OTHER_WINDOWS.append(window)


def show() -> None:
    """Blocks until every viewer window is closed, slices3d's windows included (returns at
    once for offscreen viewers)."""
    for v in list(_OPEN):
        if v.offscreen:
            continue
        v.wait()
    while _OTHER_WINDOWS:
        _OTHER_WINDOWS.pop(0).wait()


@atexit.register
def _close_all() -> None:
    # windows close with Python (like rgl's): `show()` keeps a script alive until they are closed
    for v in list(_OPEN):
        v.close()
    for w in list(_OTHER_WINDOWS):
        w.close()


def main(argv: list[str] | None = None) -> None:
    """The ``misc3d-view`` console script: the same code as the cargo binary."""
    from . import _misc3d

    args = sys.argv[1:] if argv is None else list(argv)
    if not getattr(_misc3d, "HAS_VIEWER", False):
        raise SystemExit("misc3d-view: this build of misc3d has no viewer (feature 'view')")
    raise SystemExit(_misc3d.view_main(args))


if __name__ == "__main__":
    main()
