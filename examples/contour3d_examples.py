"""The examples of misc3d's contour3d and computeContour3d help pages."""

from __future__ import annotations

import numpy as np

import misc3d
from _common import ball, example, nmix3

X20 = np.linspace(-2, 2, 20)


@example("contour3d_ex1_ball", 'contour3d(f, 4, x, x, x, engine = "standard")',
         "contour3d_ex1_ball_standard.png")
def ex1_ball():
    return misc3d.contour3d(ball, 4, X20, X20, X20, engine="none"), {}


def _corner(x, y, z):
    return (x > 0) | (y > 0) | (z > 0)


@example("contour3d_ex1_ball_corner_removed",
         'contour3d(f, 4, x, x, x, mask = function(x,y,z) x > 0 | y > 0 | z > 0, engine = "standard",\n'
         '          screen = list(x = 290, y = -20), color = "red", color2 = "white")',
         "contour3d_ex1_ball_corner_removed.png")
def ex1_corner():
    m = misc3d.contour3d(ball, 4, X20, X20, X20, mask=_corner, color="red", color2="white",
                         engine="none")
    return m, {"screen": [("x", 290), ("y", -20)]}


def w(x, y, z):
    """The seed's terrain-coloured function of the midpoints."""
    v = np.sin(x) + np.cos(2 * y) * np.sin(5 * z)
    lo, hi = v.min(), v.max()
    n = 100
    i = np.maximum(np.minimum(np.ceil(n * (v - lo) / (hi - lo)), n), 1).astype(int)
    return [misc3d.terrain_colors(n)[k - 1] for k in i]


@example("contour3d_ex1_ball_colorfun", "contour3d(f, 4, x, x, x, color = w)",
         "contour3d_ex1_ball_colorfun.png")
def ex1_colorfun():
    return misc3d.contour3d(ball, 4, X20, X20, X20, color=w, engine="none"), {}


def _f(x, y, z):
    return nmix3(x, y, z, 0.5, 0.5)


#: example 2's five levels and its grid
TH5 = np.linspace(0.05, 0.2, 5)
X40 = np.linspace(-2, 2, 40)


@example("contour3d_ex2_nmix3_alpha",
         "g(40, 5)  # contour3d(f, th, x, x, x, color = rev(heat.colors(5)), alpha = seq(0.1, 0.5, len = 5))",
         "contour3d_ex2_nmix3_alpha_standard.png")
def ex2_nested():
    col = misc3d.heat_colors(5)[::-1]
    al = np.linspace(0.1, 0.5, 5)
    return misc3d.contour3d(_f, TH5, X40, X40, X40, color=col, alpha=list(al), engine="none"), {}


@example("contour3d_ex2_nmix3_masked",
         'gs(40, 5, screen = list(z = 130, x = -80), color2 = "lightgray", cmap = rainbow)',
         "contour3d_ex2_nmix3_masked_standard.png")
def ex2_masked():
    col = misc3d.rainbow(5)[::-1]
    m = misc3d.contour3d(_f, TH5, X40, X40, X40, color=col,
                         mask=lambda x, y, z: (x > 0.25) | (y < -0.3), color2="lightgray",
                         engine="none")
    return m, {"screen": [("z", 130), ("x", -80)], "scale": False}


@example("contour3d_ex4_separate",
         "contour3dObj <- contour3d(f, 0.35, x, y, z, draw = FALSE, separate = TRUE)  # rainbow colours",
         "contour3d_ex4_separate_drawScene.png")
def ex4_separate():
    def f4(x, y, z):
        m, s = 0.5, 0.1
        from _common import dnorm

        return (0.3 * dnorm(x, -m, s) * dnorm(y, -m, s) * dnorm(z, -m, s)
                + 0.3 * dnorm(x, -2 * m, s) * dnorm(y, -2 * m, s) * dnorm(z, -2 * m, s)
                + 0.4 * dnorm(x, -3 * m, s) * dnorm(y, -3 * m, s) * dnorm(z, -3 * m, s))

    x = np.linspace(-2, 2, 20)
    parts = misc3d.contour3d(f4, 0.35, x, x, x, draw=False, separate=True)
    cols = misc3d.rainbow(len(parts))
    return [p.update(color=c) for p, c in zip(parts, cols)], {}


@example("computeContour3d",
         "v <- array(g$x^4 + g$y^4 + g$z^4, rep(50, 3)); con <- computeContour3d(v, max(v), 1);\n"
         "drawScene(makeTriangles(con))",
         "computeContour3d_standard.png")
def compute_contour():
    x = np.linspace(-2, 2, 50)
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    v = gx**4 + gy**4 + gz**4
    con = misc3d.compute_contour3d(v, v.max(), 1)
    return misc3d.make_triangles(con), {}


EXAMPLES = [ex1_ball, ex1_corner, ex1_colorfun, ex2_nested, ex2_masked, ex4_separate, compute_contour]
