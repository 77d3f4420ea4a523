"""``export_scene``: write a scene to a mesh file (the writers are in Rust)."""

from __future__ import annotations

import os
import stat
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _misc3d as _native
from ._points import Points3D
from ._triangles import Triangles3D, scene_list

__all__ = ["export_scene", "FORMATS"]

#: Format name -> file extension. ``OFF``, ``IDTF`` and ``ASY`` are misc3d's three.
FORMATS: dict[str, str] = {
    "off": ".off",
    "idtf": ".idtf",
    "asy": ".asy",
    "ply": ".ply",
    "obj": ".obj",
    "stl": ".stl",
    "glb": ".glb",
}


def _rgba(t: Triangles3D) -> NDArray[np.float64]:
    """The mesh's colours with its alpha folded in: ``(1, 4)`` or ``(N, 4)``."""
    color, alpha = t.color, t.alpha
    if len(color) == 1 and len(alpha) == 1:
        out = color.astype(np.float64, copy=True)
    else:
        out = np.array(np.broadcast_to(color, (len(t), 4)), dtype=np.float64)
    out[:, 3] = out[:, 3] * alpha
    return np.ascontiguousarray(out)


def _mesh_args(t: Triangles3D) -> tuple[Any, ...]:
    return (
        np.ascontiguousarray(t.vertices, dtype=np.float64),
        np.ascontiguousarray(t.faces, dtype=np.int32),
        np.ascontiguousarray(t.normals, dtype=np.float64),
        _rgba(t),
        t.material.as_tuple(),
    )


def _point_args(p: Points3D) -> tuple[Any, ...]:
    colors, alphas = p.colors, p.alphas
    if len(colors) == 1 and len(alphas) == 1:
        out = colors.astype(np.float64, copy=True)
    else:
        out = np.array(np.broadcast_to(colors, (len(p), 4)), dtype=np.float64)
    out[:, 3] = out[:, 3] * alphas
    return (np.ascontiguousarray(p.positions, dtype=np.float64), np.ascontiguousarray(out))


#: The formats that hold point sets.
POINT_FORMATS = ("ply", "glb")


def _special(path: str) -> bool:
    """Whether ``path`` is an existing file that is not a regular one (``/dev/stdout``, a
    pipe, a device): written in place, under its own name."""
    try:
        st = os.stat(path)
    except OSError:
        return False
    return not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode))


def _resolve(path: str, format: str | None) -> tuple[str, str]:
    if format is not None:
        if not isinstance(format, str):
            raise TypeError(f"format: expected a format name, got {type(format).__name__}")
        name = format.lower().lstrip(".")
        if name not in FORMATS:
            raise ValueError(
                f"format: unknown format {format!r}; expected one of "
                f"{', '.join(k.upper() for k in FORMATS)}"
            )
        ext = FORMATS[name]
        if not path.lower().endswith(ext) and not _special(path):
            path = path + ext
        return path, name
    suffix = os.path.splitext(path)[1].lower()
    for name, ext in FORMATS.items():
        if suffix == ext:
            return path, name
    raise ValueError(
        f"path: cannot tell the format from {path!r} (suffix {suffix!r}); use one of "
        f"{', '.join(FORMATS.values())} or pass format="
    )


def export_scene(scene: Any, path: str | os.PathLike[str], format: str | None = None) -> str:
    """Write a scene of triangle meshes to a file (misc3d's ``exportScene``, and more formats).

    Parameters
    ----------
    scene : Triangles3D, Points3D or list of them
        The meshes (and, for PLY and GLB, point sets) to write; nested lists are flattened.
    path : str or os.PathLike
        Where to write. Without ``format``, its suffix names the format.
    format : str, optional
        ``"OFF"``, ``"IDTF"``, ``"ASY"`` (misc3d's three), or ``"PLY"``, ``"OBJ"``, ``"STL"``,
        ``"GLB"`` (any case). The extension is appended to ``path`` as misc3d does, unless
        ``path`` already ends with it or is an existing file that is not a regular one
        (``/dev/stdout``, a named pipe).

    Returns
    -------
    str
        The path written (with the extension appended, where it was). OBJ also writes the
        ``.mtl`` material file beside it.

    Notes
    -----
    What each format holds (colours carry each triangle's ``color`` with its alpha multiplied
    by ``alpha``; ``color2``, ``fill`` and ``col_mesh`` are not exported):

    - ``.off``: all meshes merged; header ``vertices faces edges`` with the true edge count
      (misc3d writes ``3 × faces``); per-face ``r g b a`` floats after the indices.
    - ``.idtf``: U3D source, one MODEL per mesh (a bare Triangles3D works too, unlike misc3d)
      with vertex normals, a material with the first face's diffuse colour and opacity and,
      where faces differ in colour, a per-face diffuse colour list.
    - ``.asy``: an Asymptote program, one material per face with ``rgb()`` in 0–1 (misc3d writes
      0–255) and ``opacity()`` when some alpha < 1.
    - ``.ply``: all meshes merged; binary little-endian, float32 positions and normals, 8-bit
      RGBA per vertex (what most readers take). A mesh whose faces differ in colour has its
      vertices split per face (three per triangle) so each triangle keeps its exact colour.
    - ``.obj``: one object per mesh, normals, one MTL material per distinct colour (``Kd`` the
      colour, ``d`` the alpha).
    - ``.stl``: binary, float32, no colours (STL has no standard colour).
    - ``.glb``: glTF 2.0 binary, one mesh per mesh under a root node that turns misc3d's z-up
      into glTF's y-up. Colours are converted from sRGB to glTF's linear space: one colour
      becomes the material's ``baseColorFactor``; per-face colours a per-vertex ``COLOR_0``,
      with the vertices split per face so each triangle keeps its exact colour. Alpha < 1 sets
      ``alphaMode`` ``BLEND``.

    :class:`Points3D` elements (from :func:`image3d`) go to ``.ply`` (as vertices that no face
    uses, with their colours and alphas) and ``.glb`` (a ``POINTS`` primitive with per-point
    ``COLOR_0``; radius and sprites are not kept). The other formats hold only triangles: a
    ``TypeError`` says so.

    Files are whole or absent: a regular file is written to a temporary file beside it
    (``.NAME.PID.N.tmp``), flushed and synced, then renamed over ``path`` (OBJ's ``.mtl``
    together with its ``.obj``); on any failure the previous file stays (or none) and the
    temporary file is removed. A target that is not a regular file (``/dev/stdout``, a pipe,
    ``/dev/full``) is written in place and its write errors are raised all the same. A
    symbolic link is followed (its target is replaced; the link stays).

    Raises
    ------
    TypeError
        ``scene`` is not a scene, or holds a Points3D for a format without points; ``path`` or
        ``format`` of the wrong type.
    ValueError
        Unknown ``format``, or no ``format`` and a ``path`` suffix that names none.
    OSError
        The file cannot be written (the message names the path): a full disk, a file size
        limit, a missing folder, no permission.
    """
    items = scene_list(scene)
    p = os.fspath(path)
    if not isinstance(p, str):
        raise TypeError(f"path: expected a str or os.PathLike of str, got {type(p).__name__}")
    p, name = _resolve(p, format)
    meshes, points = [], []
    for i, t in enumerate(items):
        if isinstance(t, Triangles3D):
            meshes.append(_mesh_args(t))
        elif isinstance(t, Points3D) and name in POINT_FORMATS:
            points.append(_point_args(t))
        else:
            raise TypeError(
                f"scene: element {i} is a {type(t).__name__}; {name.upper()} files hold triangle "
                "meshes only (point sets go to .ply or .glb; leave them out here)"
            )
    written = _native.export_write(p, name, meshes, points)
    return str(written[0])
