"""misc3d: isosurfaces, 3D scenes and slices of volumes (R's misc3d for Python, on Rust).

The canonical names are snake_case; misc3d's camelCase names and the lowercase spellings of
its 2007 manual are aliases (the table ``ALIASES`` below is the one place they are defined).

The modules form layers, each importing only those below it (``tests/test_architecture.py``
checks that there is no cycle): the shared rules (``_checks``), the engine dispatch
(``_engines``), the colours, the scene classes (``_scene``), the mesh store (``_dask``), the
view arguments (``_camera``), then the engines (``_render`` the software renderer, ``view`` the
viewer client, ``_webscene``/``_html``/``_widget`` the browser, ``_export`` the files) and the
functions that make scenes (``_contour``, ``_volume``, ``_builders``, ...). Each engine
registers what it draws with ``_engines`` as it is imported here.
"""

from __future__ import annotations

import inspect as _inspect

from . import (
    _cpu,  # noqa: F401 - first: refuses a CPU the native code cannot run on
    datasets,
)
from ._builders import parametric3d, surface_triangles
from ._checks import strict_keywords as _strict_keywords
from ._colors import (
    cm_colors,
    color_names,
    gray_colors,
    heat_colors,
    rainbow,
    terrain_colors,
    topo_colors,
)
from ._contour import compute_contour3d, contour3d
from ._dask import StoredMesh, open_mesh
from ._export import export_scene, read_mesh
from ._image import Image
from ._kde import kde3d
from ._lighting import persp_lighting, phong_lighting
from ._limits import DEFAULT_OUTPUT_LIMIT, get_output_limit, output_limit, set_output_limit
from ._misc3d import __version__
from ._render import draw_scene
from ._scene import Material, Points3D, Triangles3D
from ._tetra import lines_tetrahedra, points_tetrahedra
from ._triangles import (
    make_triangles,
    scale_triangles,
    transform_triangles,
    translate_triangles,
    update_triangles,
)
from ._volume import image3d, slices3d
from ._widget import widget
from .view import SoftwareViewer, Viewer, draw_scene_view, show

# Unknown keywords raise a TypeError naming the function and the nearest valid name (the
# functions with **kwargs check theirs themselves).
for _fn in (
    cm_colors, compute_contour3d, draw_scene, draw_scene_view, export_scene, gray_colors,
    heat_colors, image3d, kde3d, lines_tetrahedra, make_triangles, persp_lighting,
    phong_lighting, points_tetrahedra, rainbow, read_mesh, scale_triangles, slices3d,
    surface_triangles, terrain_colors, topo_colors, transform_triangles, translate_triangles,
):  # fmt: skip
    if not any(p.kind == p.VAR_KEYWORD for p in _inspect.signature(_fn).parameters.values()):
        globals()[_fn.__name__] = _strict_keywords(_fn)
del _fn, _inspect

#: misc3d's own names (camelCase) and the seed manual's spellings -> canonical names.
ALIASES: dict[str, str] = {
    "computeContour3d": "compute_contour3d",
    "drawScene": "draw_scene",
    "drawscene": "draw_scene",
    "drawScene_rgl": "draw_scene_view",
    "drawscene_rgl": "draw_scene_view",
    "phongLighting": "phong_lighting",
    "perspLighting": "persp_lighting",
    "phonglighting": "phong_lighting",
    "persplighting": "persp_lighting",
    "surfaceTriangles": "surface_triangles",
    "surfacetriangles": "surface_triangles",
    "makeTriangles": "make_triangles",
    "maketriangles": "make_triangles",
    "updateTriangles": "update_triangles",
    "updatetriangles": "update_triangles",
    "translateTriangles": "translate_triangles",
    "translatetriangles": "translate_triangles",
    "scaleTriangles": "scale_triangles",
    "scaletriangles": "scale_triangles",
    "transformTriangles": "transform_triangles",
    "exportScene": "export_scene",
    "pointsTetrahedra": "points_tetrahedra",
    "linesTetrahedra": "lines_tetrahedra",
}

for _alias, _name in ALIASES.items():
    globals()[_alias] = globals()[_name]
teapot = datasets.teapot
del _alias, _name

__all__ = [
    "ALIASES",
    "DEFAULT_OUTPUT_LIMIT",
    "Image",
    "Material",
    "Points3D",
    "SoftwareViewer",
    "StoredMesh",
    "Triangles3D",
    "Viewer",
    "cm_colors",
    "color_names",
    "compute_contour3d",
    "contour3d",
    "datasets",
    "draw_scene",
    "draw_scene_view",
    "export_scene",
    "get_output_limit",
    "gray_colors",
    "heat_colors",
    "image3d",
    "kde3d",
    "lines_tetrahedra",
    "open_mesh",
    "make_triangles",
    "output_limit",
    "parametric3d",
    "persp_lighting",
    "phong_lighting",
    "points_tetrahedra",
    "rainbow",
    "read_mesh",
    "scale_triangles",
    "set_output_limit",
    "show",
    "slices3d",
    "surface_triangles",
    "teapot",
    "terrain_colors",
    "topo_colors",
    "transform_triangles",
    "translate_triangles",
    "update_triangles",
    "widget",
    "__version__",
    *ALIASES,
]
