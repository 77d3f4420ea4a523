"""A scene as the flat list of its parts, what every engine draws: meshes and point sets in
memory, with stored meshes (``contour3d(..., out=...)``) loaded.

This sits just above :mod:`misc3d._dask` (which defines the stored mesh and builds the scene's
meshes) and below the engines.
"""

from __future__ import annotations

from typing import Any

from ._dask import StoredMesh, load_checked
from ._scene import Points3D, Triangles3D

__all__ = ["scene_list"]


def scene_list(scene: object, arg: str = "scene") -> list[Any]:
    """Flattens a scene into a list of meshes and point sets (stored meshes loaded, refused
    when they need more than half the memory available).

    Raises
    ------
    TypeError
        When an element is neither a Triangles3D, a Points3D nor a stored mesh.
    """
    out: list[Any] = []

    def walk(o: object) -> None:
        if isinstance(o, (Triangles3D, Points3D)):
            out.append(o)
        elif isinstance(o, StoredMesh):
            # a stored mesh (contour3d(..., out=...)) that fits in memory
            out.append(load_checked(o, arg))
        elif isinstance(o, (list, tuple)):
            for e in o:
                walk(e)
        else:
            raise TypeError(
                f"{arg}: expected a Triangles3D, a Points3D or a list of them, got {type(o).__name__}"
            )

    walk(scene)
    return out
