"""Type stubs of the native module ``misc3d._misc3d`` (the PyO3 bindings in crates/misc3d-py).

These are internal building blocks: the public API is the ``misc3d`` package, which checks and
normalises arguments before calling them. ``python -m mypy.stubtest misc3d._misc3d`` checks
this file against the built module in CI.
"""

from collections.abc import Callable, Sequence
from os import PathLike
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "HAS_VIEWER",
    "LentRows",
    "PINNED_THREADS",
    "Picture",
    "Prepared",
    "SPREAD_THREADS",
    "__version__",
    "_kept_mesh_bytes",
    "_set_contour_hold_limit",
    "color_names",
    "contour3d_block",
    "contour3d_mesh",
    "contour_vertex_count",
    "export_write",
    "grid_mesh",
    "image3d_points",
    "kde3d_grid",
    "kde_bandwidth_nrd",
    "lighting_eval",
    "load_mesh_file",
    "mesh_area",
    "mesh_census",
    "mesh_components",
    "mesh_face_normals",
    "mesh_gather",
    "mesh_signed_volume",
    "mesh_submesh",
    "mesh_transform",
    "mesh_validate",
    "mesh_vertex_normals",
    "mesh_weld",
    "palette",
    "parse_colors",
    "png_decode",
    "png_encode",
    "render_prepare",
    "set_progress_hook",
    "slices3d_layout",
    "slices3d_render",
    "tetra_line_points",
    "tetra_lines",
    "tetra_points",
    "view_main",
    "volume_limits",
    "volume_quantiles",
    "volume_slice",
    "write_file",
]

__version__: str
HAS_VIEWER: bool
PINNED_THREADS: bool
SPREAD_THREADS: bool

_F64 = NDArray[np.float64]
_F32 = NDArray[np.float32]
_I32 = NDArray[np.int32]
_Vec3 = tuple[float, float, float] | Sequence[float]
_Material = tuple[float, float, float, float, float]

# -- builders (points/lines tetrahedra, kde3d) ---------------------------------------------
def tetra_points(points: _F64, size: _Vec3) -> tuple[_F64, _I32]: ...
def tetra_lines(
    starts: _F64, ends: _F64, lwd: _Vec3, delta: _Vec3 | None = None
) -> tuple[_F64, _I32]: ...
def tetra_line_points(starts: _F64, ends: _F64, delta: _Vec3 | None = None) -> _F64: ...
def kde3d_grid(
    x: _F64,
    y: _F64,
    z: _F64,
    n: Sequence[int],
    h: Sequence[float] | None = None,
    lims: Sequence[float] | None = None,
) -> tuple[_F64, _F64, _F64, _F64, list[float]]: ...
def kde_bandwidth_nrd(x: _F64) -> float: ...

# -- colours -------------------------------------------------------------------------------
def parse_colors(specs: Sequence[str], arg: str) -> _F64: ...
def color_names() -> list[str]: ...
def palette(
    name: str,
    n: int,
    alpha: float | None = None,
    start: float = 0.3,
    end: float = 0.9,
    gamma: float = 2.2,
) -> list[str]: ...

# -- export --------------------------------------------------------------------------------
def export_write(
    path: str | PathLike[str],
    format: str,
    meshes: Sequence[tuple[_F64, _I32, _F64, _F64, _Material]],
    points: Sequence[tuple[_F64, _F64]] = ...,
) -> list[str]: ...

def write_file(path: str | PathLike[str], data: bytes) -> None: ...

# -- progress and Ctrl-C -------------------------------------------------------------------
def set_progress_hook(hook: Callable[[str, int, int, bool], object] | None = None) -> None: ...

# -- isosurfaces ---------------------------------------------------------------------------
def contour3d_mesh(
    vol: NDArray[Any],
    level: float,
    x: _F64,
    y: _F64,
    z: _F64,
    mask: NDArray[np.bool_] | None = None,
) -> tuple[_F32, _F32, _I32]: ...
def contour_vertex_count(vol: NDArray[Any], levels: _F64) -> int: ...
def contour3d_block(
    vol: NDArray[Any],
    level: float,
    x: _F64,
    y: _F64,
    z: _F64,
    mask: NDArray[np.bool_] | None,
    cells: Sequence[Sequence[int]],
    origin: Sequence[int],
    dims: Sequence[int],
) -> tuple[_F32, _F32, _I32, NDArray[np.uint64], NDArray[np.uint64], NDArray[np.int64]]: ...
def _kept_mesh_bytes(release: bool = False) -> int: ...
def _set_contour_hold_limit(bytes: int) -> int: ...
@final
class LentRows:
    """The owner of a large mesh array lent to numpy (gives it back for reuse when freed)."""

# -- meshes --------------------------------------------------------------------------------
def grid_mesh(points: _F64, nx: int, ny: int) -> tuple[_F64, _I32, int]: ...
def mesh_validate(vertices: _F64, faces_: _I32) -> None: ...
def mesh_face_normals(vertices: _F64, faces_: _I32) -> _F64: ...
def mesh_vertex_normals(vertices: _F64, faces_: _I32) -> _F64: ...
def mesh_area(vertices: _F64, faces_: _I32) -> float: ...
def mesh_signed_volume(vertices: _F64, faces_: _I32) -> float: ...
def mesh_transform(vertices: _F64, matrix: _F64) -> _F64: ...
def mesh_weld(corners: _F64) -> tuple[_F64, _I32]: ...
def mesh_gather(vertices: _F64, faces_: _I32) -> tuple[_F64, _F64, _F64]: ...
def mesh_census(faces_: _I32) -> dict[str, int]: ...
def mesh_components(faces_: _I32, n_vertices: int) -> tuple[NDArray[np.uint32], int]: ...
def mesh_submesh(
    vertices: _F64, faces_: _I32, keep: NDArray[np.bool_]
) -> tuple[_F64, _I32, NDArray[np.uint32]]: ...

# -- the software renderer -----------------------------------------------------------------
@final
class Picture:
    """What a picture contains: lit, projected triangles, lines and splats."""

    def combined(self, other: Picture) -> Picture: ...
    def n_triangles(self) -> int: ...
    def raster(
        self,
        width: int,
        height: int,
        frame: str,
        range: tuple[float, float],
        background: Sequence[int],
        line_width: float,
        underlay: NDArray[np.uint8] | None = None,
    ) -> NDArray[np.uint8]: ...
    def svg(
        self,
        width: int,
        height: int,
        frame: str,
        range: tuple[float, float],
        background: Sequence[int],
        line_width: float,
    ) -> str: ...
    def polygons(self) -> dict[str, NDArray[Any]]: ...

@final
class Prepared:
    """A scene after its ranges and view transform: ready to be lit and composed."""

    def view_matrix(self) -> _F64: ...
    def returned_matrix(self) -> _F64: ...
    def plot_range(self) -> tuple[float, float]: ...
    def distance(self) -> float: ...
    def n_meshes(self) -> int: ...
    def lighting_inputs(self, i: int) -> tuple[_F64, _F64, _F64, _F64]: ...
    def light_builtin(self, kind: str, light: Sequence[float]) -> None: ...
    def set_lit(self, i: int, colors: _F64) -> None: ...
    def compose(
        self, fill: bool, col_mesh: Sequence[float], depth: float, col_bg: Sequence[float]
    ) -> Picture: ...

def render_prepare(
    meshes: Sequence[dict[str, Any]],
    points: Sequence[dict[str, Any]],
    lims: Sequence[tuple[float, float] | None],
    screen: Sequence[tuple[str, float]],
    scale: bool,
    aspect: tuple[float, float],
    r_mat: _F64,
    add: bool,
    distance: float,
) -> Prepared: ...
def lighting_eval(
    kind: str,
    normals: _F64,
    view: _Vec3,
    light: Sequence[float],
    color: _F64,
    color2: _F64 | None,
    alpha: _F64,
    material: _Material,
) -> _F64: ...
def png_encode(rgba: NDArray[np.uint8]) -> bytes: ...
def png_decode(data: bytes) -> NDArray[np.uint8]: ...

# -- the viewer ----------------------------------------------------------------------------
def view_main(args: Sequence[str]) -> int: ...
def load_mesh_file(
    path: str | PathLike[str],
) -> list[tuple[_F32, NDArray[np.uint32], _F32, _F32]]: ...

# -- volumes (image3d, slices3d) -----------------------------------------------------------
def volume_quantiles(v: NDArray[Any], probs: Sequence[float]) -> list[float]: ...
def volume_slice(v: NDArray[Any], axis: int, index: int, t: int = 0) -> _F64: ...
def volume_limits(v: NDArray[Any], rlim: tuple[float, float], arg: str) -> tuple[float, float]: ...
def image3d_points(
    v: NDArray[Any],
    x: _F64,
    y: _F64,
    z: _F64,
    vlim: tuple[float, float],
    ncol: int,
    breaks: Sequence[float] | None = None,
    seed: int | None = None,
) -> tuple[_F64, NDArray[np.int64]]: ...
def slices3d_layout(
    dims: Sequence[int], spacing: Sequence[float], layout: str, width: int, main: str
) -> dict[str, Any]: ...
def slices3d_render(
    vol1: NDArray[Any],
    vol2: NDArray[Any] | None,
    col1: _F64,
    rlim1: tuple[float, float],
    col2: _F64 | None,
    rlim2: tuple[float, float] | None,
    alpha: float,
    cross: bool,
    main: str,
    bg: Sequence[float],
    spacing: Sequence[float],
    layout: str,
    width: int,
    index: Sequence[int],
) -> tuple[NDArray[np.uint8], dict[str, Any]]: ...
