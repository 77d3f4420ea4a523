"""The teapot and the lighting functions: misc3d's materials, smooth shading, wire frames."""

from __future__ import annotations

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
    t = ttri()
    return t.update(material="metal", color2=misc3d.heat_colors(len(t)), smooth=1), {
        "screen": SCREEN, "scale": False}


@example("teapot_metal_heatcolor2_smooth2",
         'drawScene(updateTriangles(ttri, material = "metal", color2 = heat.colors(3751), smooth = 2), ...)',
         "teapot_metal_heatcolor2_smooth2.png")
def smooth2():
    t = ttri()
    return t.update(material="metal", color2=misc3d.heat_colors(len(t)), smooth=2), {
        "screen": SCREEN, "scale": False}


@example("teapot_perspLighting", "drawScene(ttri, lighting = perspLighting, ...)", "teapot_perspLighting.png")
def persp():
    return ttri(), {"screen": SCREEN, "scale": False, "lighting": misc3d.persp_lighting}


@example("teapot_wire", "drawScene(updateTriangles(ttri, fill = FALSE), ...)", "teapot_nested_wire.png")
def wire():
    return ttri().update(fill=False, col_mesh="black"), {"screen": SCREEN, "scale": False}


EXAMPLES = [default, _material("dull"), _material("shiny"), _material("metal"), smooth1, smooth2,
            persp, wire]
