"""The notebook widget: :func:`widget` (and ``engine="notebook"``) shows a scene with the
package's WebGL2 module through ``anywidget``; the meshes travel as binary widget buffers.

Needs the ``notebook`` extra (``pip install "misc3d[notebook]"``: anywidget, ipywidgets and
jupyter-ui-poll).
"""

from __future__ import annotations

import base64
import time
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import anywidget

from . import _engines
from . import _misc3d as _native
from ._engines import in_kernel
from ._html import module_source
from ._image import Image
from ._parts import scene_list
from ._render import draw_scene
from ._webscene import View, parts_spec, scene_spec

__all__ = ["widget", "slices_widget"]

_LAST: list[Any] = []


def _require() -> Any:
    try:
        import anywidget
    except ImportError:
        raise ImportError(
            'engine="notebook" needs anywidget: pip install "misc3d[notebook]"'
        ) from None
    return anywidget


def _binary(obj: Any) -> Any:
    """The spec with numpy arrays as memoryviews (ipywidgets sends those as binary buffers)."""
    if isinstance(obj, np.ndarray):
        return memoryview(np.ascontiguousarray(obj).tobytes())
    if isinstance(obj, dict):
        return {k: _binary(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_binary(v) for v in obj]
    return obj


def _widget_class() -> type:
    anywidget = _require()
    import traitlets

    class SceneWidget(anywidget.AnyWidget):  # type: ignore[misc,name-defined]
        """A scene in a notebook cell (WebGL2): drag turns it, the wheel or a pinch zooms, a
        right/shift drag or two fingers pan, a double click restores the first view.

        Use :func:`misc3d.widget` to make one. The picture of draw_scene is kept in the widget's
        state (``fallback_png``) and in its output as ``image/png``, so a saved notebook shows
        the scene without a kernel.
        """

        _esm = module_source()
        scene = traitlets.Dict().tag(sync=True)
        height = traitlets.Int(400).tag(sync=True)
        fallback_png = traitlets.Unicode("").tag(sync=True)
        snapshot = traitlets.Unicode("").tag(sync=True)

        def __init__(self, scene: Any, height: int = 400, **view_args: Any) -> None:
            spec, view = scene_spec(scene, height=height, **view_args)
            self._view: View = view
            self._view_args = view_args
            self._replies: dict[int, Any] = {}
            self._next_id = 0
            self._objects = list(scene_list(scene))
            png = _fallback_png(self._objects, view_args)
            super().__init__(scene=_binary(spec), height=int(height), fallback_png=png)
            self.on_msg(self._on_msg)

        def _on_msg(self, _w: Any, content: Any, buffers: Any) -> None:
            if isinstance(content, dict) and content.get("type") == "screenshot":
                self._replies[int(content.get("id", -1))] = content

        def add(self, scene: Any) -> SceneWidget:
            """Adds meshes and point sets to the shown scene (as ``Viewer.add``); the camera
            stays where it is."""
            objs = scene_list(scene)
            part, notes = parts_spec(
                objs, self._view, fill=bool(self._view_args.get("fill", True)),
                col_mesh=self._view_args.get("col_mesh"), start=len(self._objects),
            )  # fmt: skip
            import warnings

            for w in notes:
                warnings.warn(w, RuntimeWarning, stacklevel=2)
            self._objects.extend(objs)
            new = dict(self.scene)
            new["meshes"] = list(new["meshes"]) + _binary(part["meshes"])
            new["points"] = list(new["points"]) + _binary(part["points"])
            new["warnings"] = list(new.get("warnings", [])) + notes
            new["revision"] = int(new.get("revision", 0)) + 1
            self.scene = new
            return self

        def screenshot(self, timeout: float = 15.0) -> Any:
            """The canvas as an :class:`~misc3d.Image`.

            Asks the shown view for its canvas and waits for the answer (up to ``timeout``
            seconds; 2 s where the view has already sent a picture). The answer can only
            reach a kernel that is busy with the cell through jupyter-ui-poll, which works
            with ipykernel 6 but not with ipykernel 7; there, and whenever the view does not
            answer in time, the picture the view sent last is returned: it sends one after
            every change of the picture has settled (400 ms), so a screenshot taken in a
            cell after the one that showed or turned the widget is the canvas as it is.

            Raises
            ------
            RuntimeError
                No view of the widget has sent a picture (it is not shown in a running
                notebook, or the cell that shows it has not finished drawing).
            """
            ident = self._next_id
            self._next_id += 1
            self.send({"type": "screenshot", "id": ident})
            t0 = sent = time.time()
            wait = min(timeout, 2.0) if self.snapshot else timeout
            if in_kernel():
                from jupyter_ui_poll import ui_events

                # The kernel is busy with this cell: ui_events lets the browser's answer (a
                # comm message) through where it can. The request is repeated each second,
                # for a view that is still starting (it misses messages sent before it
                # listens).
                with ui_events() as poll:
                    while ident not in self._replies and time.time() - t0 < wait:
                        poll(20)
                        time.sleep(0.02)
                        if time.time() - sent > 1.0:
                            self.send({"type": "screenshot", "id": ident})
                            sent = time.time()
            reply = self._replies.pop(ident, None)
            png = reply.get("png") if reply else None
            if not png:
                png = self.snapshot
            if not png:
                raise RuntimeError(
                    f"widget.screenshot: no browser view of this widget answered within "
                    f"{wait:g} s; show the widget first (as a cell's last expression or with "
                    "IPython.display.display) and take the screenshot in a later cell"
                )
            rgba = _native.png_decode(base64.b64decode(png))
            return Image(np.asarray(rgba))

        def _repr_mimebundle_(self, **kwargs: Any) -> Any:
            data = super()._repr_mimebundle_(**kwargs)
            if isinstance(data, tuple):
                bundle, meta = data
            else:
                bundle, meta = data, {}
            if bundle is not None and self.fallback_png:
                bundle = dict(bundle)
                bundle["image/png"] = self.fallback_png
            return (bundle, meta) if isinstance(data, tuple) else bundle

    return SceneWidget


_CLASS: list[type] = []


def _cls() -> type:
    if not _CLASS:
        _CLASS.append(_widget_class())
    return _CLASS[0]


def __getattr__(name: str) -> Any:
    if name == "SceneWidget":
        return _cls()
    raise AttributeError(name)


def _fallback_png(objects: list[Any], view_args: dict[str, Any]) -> str:
    """draw_scene's picture of the first view, base64 PNG (for frontends without the widget)."""
    keep = {
        k: v for k, v in view_args.items()
        if k in ("light", "screen", "scale", "r_mat", "perspective", "distance", "fill",
                 "xlim", "ylim", "zlim", "aspect", "col_mesh", "depth")
    }  # fmt: skip
    col_bg = view_args.get("col_bg", "white")
    img = draw_scene(objects, width=400, height=400, col_bg=col_bg or "white", **keep)
    return base64.b64encode(img.png_bytes()).decode("ascii")


@_engines.provides("scene", "notebook")
def widget(
    scene: Any, add: Any = False, height: int = 400, **view_args: Any
) -> anywidget.AnyWidget:
    """Shows ``scene`` in a notebook cell: misc3d's WebGL2 viewer through ``anywidget``.

    Parameters
    ----------
    scene : Triangles3D, Points3D or a (nested) list of them
        What to draw.
    add : bool or SceneWidget
        ``True`` adds to the last widget made, a widget adds to that one (its camera stays).
    height : int
        Height of the cell's canvas in pixels (the width follows the cell).
    **view_args
        draw_scene's view arguments (``light``, ``screen``, ``scale``, ``r_mat``,
        ``perspective``, ``distance``, ``xlim``/``ylim``/``zlim``, ``aspect``, ``fill``,
        ``col_mesh``, ``col_bg``, ``depth``) and ``bbox`` (the box with ticks); the first
        picture is draw_scene's view. Other draw_scene arguments (``width``, ``polynum``, ...)
        are accepted and have no effect.

    Returns
    -------
    SceneWidget
        The widget (display it as a cell's last expression); ``.add(mesh)`` adds to it and
        ``.screenshot()`` returns its canvas as an :class:`~misc3d.Image`.

    Raises
    ------
    ImportError
        anywidget is not installed (``pip install "misc3d[notebook]"``).
    ValueError
        The scene has nothing to draw, or is too big for a browser's buffers.
    """
    cls = _cls()
    target: Any = None
    if isinstance(add, cls):
        target = add
    elif add is True and _LAST:
        target = _LAST[-1]
    if target is not None:
        return target.add(scene)
    for k in ("width", "polynum", "engine", "file", "newpage", "lighting_args"):
        view_args.pop(k, None)
    w = cls(scene, height=height, **view_args)
    _LAST[:] = [w]
    return w


@_engines.provides("slices", "notebook")
def slices_widget(a1: Any, a2: Any, index: list[int], opts: dict[str, Any]) -> Any:
    """``slices3d(..., engine="notebook")``: the three planes with ipywidgets sliders for the
    position, the time index of a 4D volume and the overlay's alpha (called by
    :func:`misc3d.slices3d` with checked arguments).

    Returns
    -------
    ipywidgets.VBox
        The panel; its ``redraw_ms`` list holds the time of each redraw (rendering and
        handing the picture to the widget), ``set(i=..., j=..., k=..., t=..., alpha=...)``
        moves it from code, ``image()`` is the current picture as an :class:`~misc3d.Image`.
    """
    anywidget = _require()
    import ipywidgets
    import traitlets

    class SlicesCanvas(anywidget.AnyWidget):  # type: ignore[misc,name-defined]
        _esm = _static_text("slices.js")
        rgba = traitlets.Bytes(b"").tag(sync=True)
        width = traitlets.Int(0).tag(sync=True)
        height = traitlets.Int(0).tag(sync=True)

    canvas = SlicesCanvas()
    dims = list(a1.shape) + [1] * (4 - a1.ndim)
    names = ["i (x)", "j (y)", "k (z)"]
    layout = ipywidgets.Layout(width="auto")
    sliders = {
        key: ipywidgets.IntSlider(value=index[n], min=0, max=dims[n] - 1, description=names[n],
                                  continuous_update=True, layout=layout)
        for n, key in enumerate("ijk")
    }  # fmt: skip
    if a1.ndim == 4:
        sliders["t"] = ipywidgets.IntSlider(value=index[3], min=0, max=dims[3] - 1,
                                            description="t", continuous_update=True,
                                            layout=layout)  # fmt: skip
    if a2 is not None:
        sliders["alpha"] = ipywidgets.FloatSlider(value=opts["alpha"], min=0.0, max=1.0,
                                                  step=0.01, description="alpha",
                                                  continuous_update=True, layout=layout)  # fmt: skip

    class SlicesPanel(ipywidgets.VBox):  # type: ignore[misc,name-defined]
        def __init__(self) -> None:
            super().__init__([canvas, ipywidgets.VBox(list(sliders.values()))])
            self.canvas = canvas
            self.sliders = sliders
            self.redraw_ms: list[float] = []
            self._rgba: Any = None

        def redraw(self, *_: Any) -> None:
            t0 = time.perf_counter()
            idx = [sliders[k].value for k in "ijk"] + [sliders["t"].value if "t" in sliders
                                                       else 0]  # fmt: skip
            alpha = float(sliders["alpha"].value) if "alpha" in sliders else opts["alpha"]
            rgba, _layout = _native.slices3d_render(
                a1, a2, opts["col1"], opts["rlim1"], opts["col2"], opts["rlim2"], alpha,
                opts["cross"], opts["main"], opts["bg"], opts["spacing"], opts["layout"],
                opts["width"], idx,
            )  # fmt: skip
            arr = np.ascontiguousarray(rgba)
            self._rgba = arr
            with canvas.hold_sync():
                canvas.width = int(arr.shape[1])
                canvas.height = int(arr.shape[0])
                canvas.rgba = arr.tobytes()
            self.redraw_ms.append(1000.0 * (time.perf_counter() - t0))

        def set(self, **values: Any) -> None:
            """Moves sliders (``i``, ``j``, ``k``, ``t``, ``alpha``) and redraws once."""
            unknown = set(values) - set(sliders)
            if unknown:
                raise ValueError(f"set: unknown sliders {sorted(unknown)}; have {list(sliders)}")
            for s in sliders.values():
                s.unobserve(self.redraw, names="value")
            try:
                for k, v in values.items():
                    sliders[k].value = v
            finally:
                for s in sliders.values():
                    s.observe(self.redraw, names="value")
            self.redraw()

        def image(self) -> Any:
            """The current picture."""
            return Image(self._rgba)

    panel = SlicesPanel()
    for s in sliders.values():
        s.observe(panel.redraw, names="value")
    panel.redraw()
    return panel


def _static_text(name: str) -> str:
    from importlib import resources

    return resources.files("misc3d").joinpath("_static", name).read_text(encoding="utf-8")
