"""The teapot and the lighting functions: misc3d's materials, smooth shading, wire frames,
nested scenes built with ``scale_triangles`` and ``translate_triangles``."""

from __future__ import annotations

import numpy as np

import misc3d
from _common import example

SCREEN = [("y", -30), ("x", 40)]


def ttri() -> misc3d.Triangles3D:
    return misc3d.datasets.teapot(color="red", color2="green")


@example("teapot_default", "drawScene(ttri, screen = list(y = -30, x = 40), scale = FALSE)",
         "teapot_default.png")
def default():
    return ttri(), {"screen": SCREEN, "scale": False}


def _material(name: str):
    @example(f"teapot_{name}", f'drawScene(updateTriangles(ttri, material = "{name}"), ...)',
             f"teapot_{name}.png")
    def run():
        return ttri().update(material=name), {"screen": SCREEN, "scale": False}

    return run


@example("teapot_metal_heatcolor2_smooth1",
         'drawScene(updateTriangles(ttri, material = "metal", color2 = heat.colors(3751), smooth = 1), ...)',
         "teapot_metal_heatcolor2_smooth1.png")
def smooth1():
    return _metal_heat(smooth=1)


@example("teapot_metal_heatcolor2_smooth2",
         'drawScene(updateTriangles(ttri, material = "metal", color2 = heat.colors(3751), smooth = 2), ...)',
         "teapot_metal_heatcolor2_smooth2.png")
def smooth2():
    return _metal_heat(smooth=2)


def _metal_heat(smooth):
    """The teapot in metal with heat colours on its back faces, smoothed ``smooth`` times."""
    t = ttri()
    return t.update(material="metal", color2=misc3d.heat_colors(len(t)), smooth=smooth), {
        "screen": SCREEN, "scale": False}


@example("teapot_perspLighting", "drawScene(ttri, lighting = perspLighting, ...)", "teapot_perspLighting.png")
def persp():
    return ttri(), {"screen": SCREEN, "scale": False, "lighting": misc3d.persp_lighting}


@example("teapot_wire", "drawScene(updateTriangles(ttri, fill = FALSE), ...)")
def wire():
    return ttri().update(fill=False, col_mesh="black"), {"screen": SCREEN, "scale": False}


@example("teapot_nested_wire",
         """ttri <- makeTriangles(teapot$vertices, teapot$edges, color = "red")
c <- rowMeans(range(ttri))   # the teapot's centre
inner <- translateTriangles(scaleTriangles(ttri, 0.5), c[1] / 2, c[2] / 2, c[3] / 2)
drawScene(list(updateTriangles(ttri, color = "blue", fill = FALSE), inner), ...)""",
         "teapot_nested_wire.png")
def nested_wire():
    t = misc3d.datasets.teapot(color="red")
    lo, hi = t.vertices.min(axis=0), t.vertices.max(axis=0)
    c = (lo + hi) / 2
    # scaled about the origin by 0.5, then moved back so both teapots share their centre
    inner = misc3d.translate_triangles(misc3d.scale_triangles(t, 0.5), *(c / 2))
    outer = t.update(color="blue", fill=False, col_mesh="blue")
    return [outer, inner], {"screen": SCREEN, "scale": False}


def binorm(material: str = "default") -> misc3d.Triangles3D:
    """``zz``: the bivariate normal density surface of misc3d's lighting pictures."""
    x = np.linspace(-2, 2, 30)
    zz = misc3d.surface_triangles(x, x, lambda x, y: 2 * np.exp(-0.5 * (x**2 + y**2)))
    return zz.update(material=material)


@example("lighting_binorm_phong_default",
         """zz <- surfaceTriangles(seq(-2, 2, len = 30), seq(-2, 2, len = 30),
                      function(x, y) 2 * exp(-0.5 * (x^2 + y^2)))
drawScene(zz, lighting = phongLighting, light = c(.5, .5, 1))""",
         "lighting_binorm_phong_default.png")
def binorm_phong():
    return binorm(), {"lighting": misc3d.phong_lighting, "light": (0.5, 0.5, 1)}


def _binorm_material(name: str):
    @example(f"lighting_binorm_{name}",
             f'drawScene(updateTriangles(zz, material = "{name}"), light = c(.5, .5, 1))',
             f"lighting_binorm_{name}.png")
    def run():
        return binorm(name), {"light": (0.5, 0.5, 1)}

    return run


@example("lighting_binorm_persp", "drawScene(zz, lighting = perspLighting, light = c(.5, .5, 1))",
         "lighting_binorm_persp.png")
def binorm_persp():
    return binorm(), {"lighting": misc3d.persp_lighting, "light": (0.5, 0.5, 1)}


EXAMPLES = [default, _material("dull"), _material("shiny"), _material("metal"), smooth1, smooth2,
            persp, wire, nested_wire, binorm_phong, _binorm_material("dull"),
            _binorm_material("shiny"), _binorm_material("metal"), binorm_persp]
