"""The examples of misc3d's kde3d, pointsTetrahedra and linesTetrahedra help pages."""

from __future__ import annotations

import numpy as np

import misc3d
from _common import example


def _density():
    q = misc3d.datasets.quakes()
    gx, gy, gz, d = misc3d.kde3d(q["long"], q["lat"], -q["depth"], n=40)
    return q, gx, gy, gz, d


@example("kde3d_quakes",
         "d <- kde3d(long, lat, -depth, n = 40)\n"
         'contour3d(d$d, exp(-12), d$x/22, d$y/28, d$z/640, color = "green", color2 = "gray",\n'
         '          scale = FALSE, engine = "standard")',
         "kde3d_quakes_contour_standard.png")
def kde_contour():
    _, gx, gy, gz, d = _density()
    v = misc3d.contour3d(d, np.exp(-12), gx / 22, gy / 28, gz / 640, color="green", color2="gray",
                         engine="none")
    return v, {"scale": False}


@example("pointsTetrahedra_quakes",
         "p <- pointsTetrahedra(long/22, lat/28, -depth/640, size = 0.005); drawScene(list(v, p))",
         "pointsTetrahedra_quakes.png")
def points():
    q, gx, gy, gz, d = _density()
    v = misc3d.contour3d(d, np.exp(-12), gx / 22, gy / 28, gz / 640, color="green", color2="gray",
                         draw=False)
    p = misc3d.points_tetrahedra(q["long"] / 22, q["lat"] / 28, -q["depth"] / 640, size=0.005)
    return [v, p], {}


@example("linesTetrahedra",
         "p <- pointsTetrahedra(...); l <- linesTetrahedra(..., lwd = 0.4, col = \"red\"); drawScene(list(p, l))",
         "linesTetrahedra_drawScene.png")
def lines():
    p = misc3d.points_tetrahedra(x=[100, 100, 257, 257], y=[100, 100, 257, 257],
                                 z=[100, 257, 257, 100], size=1)
    ln = misc3d.lines_tetrahedra(x=np.array([[100, 257], [100, 257]]),
                                 y=np.array([[100, 257], [100, 257]]),
                                 z=np.array([[100, 257], [257, 100]]), lwd=0.4, color="red")
    return [p, ln], {}


EXAMPLES = [kde_contour, points, lines]
