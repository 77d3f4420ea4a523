"""Fingerprints of misc3d's behaviour: the hashes of the meshes of the four benchmark volumes
and of the pictures of twelve scenes, to show that a refactoring changed nothing.

Meshes: ``compute_contour3d`` of sphere, gyroid, nmix3 and smoothed white noise (the
definitions of ``../shared/bench/volumes.py``, at n = 96), one SHA-1 per volume over its
vertices, normals and faces (the arrays' bytes, in the order misc3d makes them).

Pictures: ``draw_scene(..., width=320, height=320).to_numpy()`` of twelve scenes (the four
meshes, the teapot, the five translucent nmix3 levels, the volcano surface, a parametric
surface, the quakes as points, a scene of mesh and points, and three views/lightings of the
gyroid), one SHA-1 per picture over its RGBA bytes.

Run ``python benches/fingerprint.py`` before and after a change and compare the two outputs
(``--json FILE`` also writes them as JSON).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math

import numpy as np

import misc3d


def _axis(lo: float, hi: float, n: int) -> np.ndarray:
    return np.linspace(lo, hi, n)


def _grid(lo: float, hi: float, n: int) -> tuple[np.ndarray, ...]:
    x = _axis(lo, hi, n)
    return tuple(np.meshgrid(x, x, x, indexing="ij"))


def _dnorm(x: np.ndarray, mu: float, sd: float) -> np.ndarray:
    return np.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi))


def nmix3(n: int) -> np.ndarray:
    """misc3d's three-normal mixture density on ``[-2, 2]^3`` (float32)."""
    x, y, z = _grid(-2, 2, n)
    m, s = 0.5, 0.5

    def nd(mx: float, my: float, mz: float) -> np.ndarray:
        return _dnorm(x, mx, s) * _dnorm(y, my, s) * _dnorm(z, mz, s)

    f = 0.4 * nd(m, m, m) + 0.3 * nd(-m, -m, -m) + 0.3 * nd(m, -1.5 * m, m)
    return f.astype(np.float32)


def volumes(n: int = 96) -> dict[str, tuple[np.ndarray, float, float]]:
    """The four benchmark volumes as ``(vol, level, half-width)``."""
    out = {}
    x, y, z = _grid(-2, 2, n)
    out["sphere"] = ((x * x + y * y + z * z).astype(np.float32), 4.0, 2.0)
    x, y, z = _grid(-3 * math.pi, 3 * math.pi, n)
    g = np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)
    out["gyroid"] = (g.astype(np.float32), 0.0, 3 * math.pi)
    out["nmix3"] = (nmix3(n), 0.1, 2.0)
    w = np.random.default_rng(1).standard_normal((n, n, n))
    # a 3-point box filter per axis, edges reflected (scipy's uniform_filter, size 3)
    for a in range(3):
        p = np.concatenate([np.take(w, [0], axis=a), w, np.take(w, [n - 1], axis=a)], axis=a)
        w = (
            np.take(p, range(0, n), axis=a)
            + np.take(p, range(1, n + 1), axis=a)
            + np.take(p, range(2, n + 2), axis=a)
        ) / 3.0
    out["noise"] = (w.astype(np.float32), 0.0, 1.0)
    return out


def sha(*arrays: np.ndarray) -> str:
    h = hashlib.sha1()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def meshes(n: int = 96) -> tuple[dict[str, str], dict[str, misc3d.Triangles3D]]:
    hashes, scenes = {}, {}
    for name, (vol, level, hw) in volumes(n).items():
        x = np.linspace(-hw, hw, n)
        t = misc3d.contour3d(vol, level, x, x, x, draw=False, color="orange")
        hashes[name] = sha(t.vertices, t.normals, t.faces)
        scenes[name] = t
    return hashes, scenes


def pictures(scenes: dict[str, misc3d.Triangles3D]) -> dict[str, str]:
    def pic(scene, **kw) -> str:
        return sha(misc3d.draw_scene(scene, width=320, height=320, **kw).to_numpy())

    out = {name: pic(t) for name, t in scenes.items()}
    out["teapot"] = pic(misc3d.datasets.teapot(color="tan"))
    vol = nmix3(40)
    x = np.linspace(-2, 2, 40)
    lev = [0.05, 0.1, 0.15, 0.2]
    out["nmix3_levels"] = pic(
        misc3d.contour3d(
            vol, lev, x, x, x, draw=False, alpha=[0.2, 0.3, 0.4, 0.5],
            color=misc3d.heat_colors(4),
        )
    )  # fmt: skip
    z = misc3d.datasets.volcano()
    out["volcano"] = pic(
        misc3d.surface_triangles(
            np.arange(z.shape[0]) * 10.0, np.arange(z.shape[1]) * 10.0, z, color="green"
        )
    )
    out["parametric"] = pic(
        misc3d.parametric3d(
            lambda u, v: np.cos(u) * np.sin(v),
            lambda u, v: np.sin(u) * np.sin(v),
            lambda u, v: np.cos(v),
            umin=0, umax=2 * np.pi, vmin=0, vmax=np.pi, draw=False, color="red",
        )
    )  # fmt: skip
    q = misc3d.datasets.quakes()
    pts = misc3d.Points3D(
        np.column_stack([q["long"], q["lat"], -q["depth"] / 100.0]), colors=[0.0, 0.0, 1.0, 1.0]
    )
    out["quakes_points"] = pic(pts)
    out["mesh_and_points"] = pic(
        [scenes["sphere"], misc3d.Points3D([[0, 0, 0]], colors=[1.0, 0.0, 0.0, 1.0], radius=8.0)]
    )
    g = scenes["gyroid"]
    out["gyroid_view"] = pic(g, screen={"x": 30, "y": -20})
    out["gyroid_persp"] = pic(g, perspective=True, distance=0.5)
    out["gyroid_lighting"] = pic(misc3d.update_triangles(g, material="shiny"), light=(1, 1, 1))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the hashes to this file")
    args = ap.parse_args()
    mh, scenes = meshes()
    ph = pictures(scenes)
    for k, v in mh.items():
        print(f"mesh    {k:16s} {v}")
    for k, v in ph.items():
        print(f"picture {k:16s} {v}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"meshes": mh, "pictures": ph}, fh, indent=1)


if __name__ == "__main__":
    main()
