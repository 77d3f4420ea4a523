"""Mesh files: :func:`export_scene` writes a scene (the writers are in Rust), :func:`read_mesh`
reads the formats it writes."""

from __future__ import annotations

import os
import stat
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _dask, _engines
from . import _misc3d as _native
from ._checks import unexpected_keyword
from ._convert import ORIENTATIONS, orient, read_parts
from ._dask import StoredMesh
from ._html import write_html
from ._parts import scene_list
from ._scene import Points3D, SceneSpec, Triangles3D

__all__ = ["export_scene", "read_mesh", "FORMATS"]

#: Format name -> file extension. ``OFF``, ``IDTF`` and ``ASY`` are misc3d's three.
FORMATS: dict[str, str] = {
    "off": ".off",
    "idtf": ".idtf",
    "asy": ".asy",
    "ply": ".ply",
    "obj": ".obj",
    "stl": ".stl",
    "glb": ".glb",
    "html": ".html",
}


def _with_alpha(color: NDArray[Any], alpha: NDArray[Any], n: int) -> NDArray[np.float64]:
    """``(1, 4)`` or ``(n, 4)`` RGBA rows with the opacities ``alpha`` folded in: one row when
    both hold one value, ``n`` rows otherwise."""
    if len(color) == 1 and len(alpha) == 1:
        out = color.astype(np.float64, copy=True)
    else:
        out = np.array(np.broadcast_to(color, (n, 4)), dtype=np.float64)
    out[:, 3] = out[:, 3] * alpha
    return np.ascontiguousarray(out)


def _rgba(t: Triangles3D) -> NDArray[np.float64]:
    """The mesh's colours with its alpha folded in: ``(1, 4)`` or ``(N, 4)``."""
    return _with_alpha(t.color, t.alpha, len(t))


def _mesh_args(t: Triangles3D) -> tuple[Any, ...]:
    return (
        np.ascontiguousarray(t.vertices, dtype=np.float64),
        np.ascontiguousarray(t.faces, dtype=np.int32),
        np.ascontiguousarray(t.normals, dtype=np.float64),
        _rgba(t),
        t.material.as_tuple(),
    )


def _point_args(p: Points3D) -> tuple[Any, ...]:
    rgba = _with_alpha(p.colors, p.alphas, len(p))
    return (np.ascontiguousarray(p.positions, dtype=np.float64), rgba)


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


#: Each format's default ``orientation``: misc3d's three keep misc3d's winding (their files
#: match R's); the others are read by tools that expect outward normals (3D printing, glTF
#: viewers that cull back faces, trimesh, MeshLab).
DEFAULT_ORIENTATION: dict[str, str] = {
    "off": "keep",
    "idtf": "keep",
    "asy": "keep",
    "ply": "outward",
    "obj": "outward",
    "stl": "outward",
    "glb": "outward",
}


@_engines.provides("file", "export")
def export_scene(
    scene: SceneSpec,
    path: str | os.PathLike[str],
    format: str | None = None,
    orientation: str | None = None,
    **options: Any,
) -> str:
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
    orientation : {"keep", "outward", "inward"}, optional
        The winding written. ``"keep"`` writes misc3d's (an isosurface's triangles face
        decreasing values, so a ball encloses a negative signed volume, as in R);
        ``"outward"`` turns each mesh whose signed volume about its centroid is negative
        over, so closed meshes enclose a positive volume (what STL for 3D printing, glTF and
        trimesh expect). Default: ``"keep"`` for OFF, IDTF and ASY (misc3d's formats, as R
        writes them), ``"outward"`` for PLY, OBJ, STL and GLB. Normals (STL's facet normals
        included) always agree with the winding written.
    **options
        For ``.html`` only: draw_scene's view arguments (``light``, ``screen``, ``scale``,
        ``r_mat``, ``perspective``, ``distance``, ``xlim``/``ylim``/``zlim``, ``aspect``,
        ``fill``, ``col_mesh``, ``col_bg``, ``depth``), ``bbox`` (the box with ticks) and
        ``title``.

    Returns
    -------
    str
        The path written (with the extension appended, where it was). OBJ also writes the
        ``.mtl`` material file beside it.

    Notes
    -----
    What each format holds (colours carry each triangle's colour on the side the file's
    winding faces, with its alpha multiplied by ``alpha``: a mesh turned over by
    ``orientation="outward"`` exports its ``color2``, the colour its outside shows in the
    picture; ``fill`` and ``col_mesh`` are not exported):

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
    - ``.html``: one self-contained page (no network) that draws the scene with WebGL2 and
      turns it under mouse and touch: the package's viewer module inline and the geometry as
      base64 of deflated float32/uint32/uint8 buffers. It starts at draw_scene's view with
      its lighting (phong, the four materials, ``smooth``), per-face colours, translucent
      surfaces sorted back to front, and points. Drag turns (pi per drag across the shorter
      side), the wheel or a pinch zooms, a right/shift drag or two fingers pan, a double
      click restores the first view.

    A :class:`StoredMesh` (from ``contour3d(..., out=...)`` or :func:`open_mesh`) is streamed
    to ``.ply``, ``.stl`` and ``.glb`` (GLB up to its 4 GiB limit) a block of rows at a time,
    without loading it (positions and normals; PLY keeps the shared vertices, STL writes each
    triangle's corners and normal); other formats load it first.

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

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import misc3d
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> tea = misc3d.datasets.teapot()
    >>> misc3d.export_scene(tea, d / "teapot.glb").endswith("teapot.glb")
    True
    >>> misc3d.export_scene(tea, d / "teapot", "OFF").endswith("teapot.off")  # misc3d's form
    True
    >>> sorted(p.name for p in d.iterdir())
    ['teapot.glb', 'teapot.off']
    """
    p = os.fspath(path)
    if not isinstance(p, str):
        raise TypeError(f"path: expected a str or os.PathLike of str, got {type(p).__name__}")
    p, name = _resolve(p, format)
    if name == "html":
        if orientation is not None:
            raise ValueError("orientation: an HTML page draws both sides; leave it out for .html")
        return write_html(scene_list(scene), p, **options)
    if options:
        key = sorted(options)[0]
        msg = str(unexpected_keyword("export_scene", key, ["scene", "path", "format", "orientation"]))
        # draw_scene's view options (light, screen, bbox, ...) are taken by .html pages only
        raise TypeError(msg.replace(f"argument {key!r}", f"argument {key!r} (view options are for .html)", 1))
    if isinstance(scene, StoredMesh) and name in ("ply", "stl", "glb"):
        # A stored mesh is streamed, a block of rows at a time, never loaded whole, in the
        # winding it was stored with (misc3d's): re-orienting it would need it whole.
        if orientation not in (None, "keep"):
            raise ValueError(
                f"orientation: a stored mesh is streamed in misc3d's winding; {orientation!r} "
                "needs the mesh in memory (misc3d.open_mesh(...).load(), then export that)"
            )
        return _dask.stream_export(scene, p, name)
    orient_to = DEFAULT_ORIENTATION[name] if orientation is None else orientation
    if orient_to not in ORIENTATIONS:
        raise ValueError(f"orientation: expected one of {ORIENTATIONS}, got {orientation!r}")
    items = scene_list(scene)
    meshes, points = [], []
    for i, t in enumerate(items):
        if isinstance(t, Triangles3D):
            meshes.append(_mesh_args(orient(t, orient_to)))
        elif isinstance(t, Points3D) and name in POINT_FORMATS:
            points.append(_point_args(t))
        else:
            raise TypeError(
                f"scene: element {i} is a {type(t).__name__}; {name.upper()} files hold triangle "
                "meshes only (point sets go to .ply or .glb; leave them out here)"
            )
    written = _native.export_write(p, name, meshes, points)
    return str(written[0])


def read_mesh(path: str | os.PathLike[str]) -> Triangles3D | list[Triangles3D]:
    """Reads a mesh file of a format :func:`export_scene` writes.

    Parameters
    ----------
    path : str or os.PathLike
        ``.off``, ``.ply``, ``.obj`` (with its ``.mtl``), ``.glb`` (or ``.gltf``) or ``.stl``
        (binary or ASCII). IDTF and Asymptote files are programs for other tools and are not
        read.

    Returns
    -------
    Triangles3D or list of Triangles3D
        One mesh per mesh in the file (a list where there are several), with per-triangle
        colours (per-vertex colours become their mean over each triangle; STL has none and
        reads as misc3d's default red). The winding is the file's.

    Raises
    ------
    ValueError
        For an unsupported suffix or a malformed file (the message says where).
    OSError
        When the file cannot be read.
    """
    out = [Triangles3D(v, f, **props) for v, f, props in read_parts(path)]
    return out[0] if len(out) == 1 else out
