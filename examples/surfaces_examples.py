"""The examples of misc3d's drawScene, surfaceTriangles and parametric3d help pages."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import misc3d
from _common import example
from misc3d._misc3d import png_decode  # the viewer's screenshot back into an Image


def vtri() -> misc3d.Triangles3D:
    z = 2 * misc3d.datasets.volcano()
    x = 10 * np.arange(1, z.shape[0] + 1)
    y = 10 * np.arange(1, z.shape[1] + 1)
    return misc3d.surface_triangles(x, y, z, color="green3")


VOLCANO_SCREEN = [("x", 40), ("y", -40), ("z", -135)]


@example("drawScene_volcano_default", "drawScene(vtri, scale = FALSE)", "drawScene_volcano_default.png")
def volcano_default():
    return vtri(), {"scale": False}


@example("drawScene_volcano_screen", "drawScene(vtri, screen = list(x = 40, y = -40, z = -135), scale = FALSE)",
         "drawScene_volcano_screen.png")
def volcano_screen():
    return vtri(), {"screen": VOLCANO_SCREEN, "scale": False}


@example("drawScene_volcano_persp",
         "drawScene(vtri, screen = list(x = 40, y = -40, z = -135), scale = FALSE, perspective = TRUE)",
         "drawScene_volcano_persp.png")
def volcano_persp():
    return vtri(), {"screen": VOLCANO_SCREEN, "scale": False, "perspective": True}


@example("drawScene_volcano_persp_depth0.4",
         "drawScene(vtri, screen = list(x = 40, y = -40, z = -135), scale = FALSE,\n"
         "          perspective = TRUE, depth = 0.4)",
         "drawScene_volcano_persp_depth0.4.png")
def volcano_depth():
    return vtri(), {"screen": VOLCANO_SCREEN, "scale": False, "perspective": True, "depth": 0.4}


@example("surfaceTriangles_paraboloid",
         "drawScene(surfaceTriangles(seq(-1, 1, len = 30), seq(-1, 1, len = 30),\n"
         '                           function(x, y) (x^2 + y^2), color2 = "green"))',
         "surfaceTriangles_paraboloid.png")
def paraboloid():
    x = np.linspace(-1, 1, 30)
    return misc3d.surface_triangles(x, x, lambda x, y: x**2 + y**2, color2="green"), {}


@example("surfaceTriangles_paraboloid_rgl",
         "drawScene.rgl(surfaceTriangles(seq(-1, 1, len = 30), seq(-1, 1, len = 30),\n"
         '                               function(x, y) (x^2 + y^2), color2 = "green"))\n'
         "(the interactive viewer's picture: a screenshot, headless where there is no display)",
         "surfaceTriangles_paraboloid.png")
def paraboloid_rgl():
    x = np.linspace(-1, 1, 30)
    s = misc3d.surface_triangles(x, x, lambda x, y: x**2 + y**2, color2="green")
    v = misc3d.draw_scene_view(s)
    if isinstance(v, misc3d.Image):  # no display, and MISC3D_VIEW is not "offscreen"
        return v
    try:
        with tempfile.TemporaryDirectory() as d:
            png = v.screenshot(Path(d) / "viewer.png", 600, 600).read_bytes()
    finally:
        v.close()
    return misc3d.Image(png_decode(png))


def _rou_normal(u, v):
    return np.exp(-0.5 * (u**2 + v**2 - 2 * 0.75 * u * v) / np.sqrt(1 - 0.75**2)) ** (1 / 3)


def _qcauchy(p):
    return np.tan(np.pi * (p - 0.5))


QC = _qcauchy(np.arange(1, 101) / 101)


@example("parametric3d_ex1_rou_normal_grid100",
         "parametric3d(fx = ..., umin = -20, umax = 20, vmin = -20, vmax = 20, n = 100)",
         "parametric3d_ex1_rou_normal_grid100.png")
def rou_normal_grid():
    t = misc3d.parametric3d(lambda u, v: u * _rou_normal(u, v), lambda u, v: v * _rou_normal(u, v),
                            _rou_normal, umin=-20, umax=20, vmin=-20, vmax=20, n=100, engine="none")
    return t, {}


@example("parametric3d_ex1_rou_normal_qcauchy",
         'parametric3d(..., u = qcauchy((1:100)/101), v = qcauchy((1:100)/101), engine = "standard",\n'
         "             scale = FALSE, screen = list(x = -90, y = 20))",
         "parametric3d_ex1_rou_normal_qcauchy.png")
def rou_normal_qc():
    t = misc3d.parametric3d(lambda u, v: u * _rou_normal(u, v), lambda u, v: v * _rou_normal(u, v),
                            _rou_normal, u=QC, v=QC, engine="none")
    return t, {"scale": False, "screen": [("x", -90), ("y", 20)]}


def _dt2(t):
    """R's dt(t, 2)."""
    return 1 / (2 * np.sqrt(2)) * (1 + t**2 / 2) ** -1.5


def _rou_t(u, v):
    return (_dt2(u) * _dt2(v)) ** (1 / 3)


@example("parametric3d_ex2_rou_t_grid100",
         'parametric3d(fx = function(u,v) u*(dt(u,2) * dt(v,2))^(1/3), ..., n = 100, color = "green")',
         "parametric3d_ex2_rou_t_grid100.png")
def rou_t_grid():
    t = misc3d.parametric3d(lambda u, v: u * _rou_t(u, v), lambda u, v: v * _rou_t(u, v), _rou_t,
                            umin=-20, umax=20, vmin=-20, vmax=20, n=100, color="green", engine="none")
    return t, {}


@example("parametric3d_ex2_rou_t_qcauchy",
         'parametric3d(..., u = qcauchy((1:100)/101), v = qcauchy((1:100)/101), color = "green",\n'
         '             engine = "standard", scale = FALSE)',
         "parametric3d_ex2_rou_t_qcauchy.png")
def rou_t_qc():
    t = misc3d.parametric3d(lambda u, v: u * _rou_t(u, v), lambda u, v: v * _rou_t(u, v), _rou_t,
                            u=QC, v=QC, color="green", engine="none")
    return t, {"scale": False}


def _rev(**props):
    return misc3d.parametric3d(
        lambda u, v: u,
        lambda u, v: np.sin(v) * (u**3 + 2 * u**2 - 2 * u + 2) / 5,
        lambda u, v: np.cos(v) * (u**3 + 2 * u**2 - 2 * u + 2) / 5,
        umin=-2.3, umax=1.3, vmin=0, vmax=2 * np.pi, engine="none", **props,
    )


@example("parametric3d_ex3_revolution",
         "parametric3d(fx = function(u,v) u, fy = ..., umin = -2.3, umax = 1.3, vmin = 0, vmax = 2*pi)",
         "parametric3d_ex3_revolution_default.png")
def revolution():
    return _rev(), {}


@example("parametric3d_ex3_revolution_shiny",
         'parametric3d(..., engine = "standard", scale = FALSE, color = "red", color2 = "blue",\n'
         '             material = "shiny")',
         "parametric3d_ex3_revolution_shiny.png")
def revolution_shiny():
    return _rev(color="red", color2="blue", material="shiny"), {"scale": False}


EXAMPLES = [volcano_default, volcano_screen, volcano_persp, volcano_depth, paraboloid,
            paraboloid_rgl,
            rou_normal_grid, rou_normal_qc, rou_t_grid, rou_t_qc, revolution, revolution_shiny]
