"""``export_scene(scene, "x.html")``: one self-contained page with the scene and its viewer.

The page holds the package's own ES module (``_static/misc3d.js``) inline and the geometry as
base64 of its deflated binary buffers; it loads nothing else, so it opens offline and can be
mailed or put on a website (misc3d's counterpart of rgl's ``writeWebGL``).
"""

from __future__ import annotations

import base64
import html
import json
import os
import zlib
from importlib import resources
from typing import Any

import numpy as np

from ._webscene import scene_spec

__all__ = ["module_source", "write_html", "page_html", "pack_buffers"]


def module_source() -> str:
    """The viewer's ES module (the widget's ``_esm``, and the page's script)."""
    return resources.files("misc3d").joinpath("_static", "misc3d.js").read_text(encoding="utf-8")


def _delta_shuffle(a: np.ndarray) -> bytes:
    """uint32 values as their differences (mod 2^32) with the bytes of each value grouped by
    significance: triangle indices, whose differences are small, then deflate 2-150x smaller
    than as they are (a UV sphere: 830 kB -> 4 kB; an isosurface 765 kB -> 448 kB)."""
    v = np.ascontiguousarray(a, dtype=np.uint32).ravel()
    d = np.diff(v.astype(np.int64), prepend=0).astype(np.uint32)  # wraps mod 2^32
    return np.ascontiguousarray(d.view(np.uint8).reshape(-1, 4).T).tobytes()


def pack_buffers(obj: Any, level: int = 6) -> Any:
    """``obj`` with every numpy array replaced by ``{"b64": ..., "z": 1}`` (deflated); uint32
    arrays are delta-coded and byte-shuffled first (``"f": "ds4"``)."""
    if isinstance(obj, np.ndarray):
        if obj.dtype == np.uint32 and obj.size:
            raw = _delta_shuffle(obj)
            out = {"b64": base64.b64encode(zlib.compress(raw, level)).decode("ascii"), "z": 1,
                   "f": "ds4"}  # fmt: skip
            return out
        raw = np.ascontiguousarray(obj).tobytes()
        return {"b64": base64.b64encode(zlib.compress(raw, level)).decode("ascii"), "z": 1}
    if isinstance(obj, dict):
        return {k: pack_buffers(v, level) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [pack_buffers(v, level) for v in obj]
    return obj


def _strip_exports(src: str) -> str:
    # An inline module's exports reach nothing; the bootstrap calls mount() in the same script.
    out = []
    for line in src.splitlines():
        if line.startswith("export default"):
            continue
        if line.startswith("export "):
            line = line[len("export ") :]
        out.append(line)
    return "\n".join(out)


def page_html(spec: dict[str, Any], title: str = "misc3d scene") -> str:
    """The page's text for a scene spec (from :func:`misc3d._webscene.scene_spec`)."""
    data = json.dumps(pack_buffers(spec), separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")
    src = _strip_exports(module_source()).replace("</script", "<\\/script")
    t = html.escape(title)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<meta name=\"generator\" content=\"misc3d\">\n<title>{t}</title>\n"
        "<style>html,body{margin:0;height:100%;background:#fff}"
        "#misc3d{width:100vw;height:100vh}</style>\n</head>\n<body>\n"
        "<div id=\"misc3d\"></div>\n"
        f"<script type=\"application/json\" id=\"misc3d-scene\">{data}</script>\n"
        "<noscript>This page draws a 3D scene with JavaScript and WebGL2.</noscript>\n"
        "<script type=\"module\">\n"
        f"{src}\n"
        "const spec = JSON.parse(document.getElementById(\"misc3d-scene\").textContent);\n"
        "globalThis.misc3dReady = mount(document.getElementById(\"misc3d\"), spec, "
        "{ fill: true });\n"
        "</script>\n</body>\n</html>\n"
    )


def write_html(scene: Any, path: str, title: str | None = None, **view_args: Any) -> str:
    """Writes ``scene`` as one self-contained HTML page; see :func:`misc3d.export_scene`."""
    spec, _ = scene_spec(scene, **view_args)
    text = page_html(spec, title or os.path.splitext(os.path.basename(path))[0])
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path
