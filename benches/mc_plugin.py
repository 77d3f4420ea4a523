"""misc3d as a peer of ``shared/bench/peers_mc.py`` (``--plugin benches/mc_plugin.py``).

Times ``misc3d.contour3d(vol, level, engine="none")`` from Python: argument checks, the
native MC33 kernel (GIL released, rayon on all cores) and the ``Triangles3D`` wrapper. The
peer's vertices are in array-index coordinates because no grids are passed (the default grids
are ``0..n-1``), axis 0 = x as in ``volumes.py``.
"""

from __future__ import annotations

import peers_mc  # type: ignore[import-not-found]

import misc3d


def run(vol, level):  # noqa: ANN001, ANN201 - the peers_mc calling convention
    m = misc3d.contour3d(vol, level, engine="none")
    return m.vertices, m.faces


peers_mc.register(
    "misc3d",
    run,
    note="misc3d.contour3d(vol, level, engine='none'): MC33 (decider + interior test), "
    "float32 vertices + gradient normals, int32 faces, rayon on all cores",
)
