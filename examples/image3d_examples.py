"""The examples of misc3d's image3d help page, drawn by the standard engine (splats).

Usage: ``python examples/image3d_examples.py [OUTDIR]`` (default ``gallery``) writes one PNG per
example.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import misc3d
from _common import example, nmix3

R_SETUP = ("f <- function(x,y,z) nmix3(x,y,z,.5,.5); x <- seq(-2,2,len=50)\n"
           "g <- expand.grid(x = x, y = x, z = x)\n"
           "v <- array(f(g$x, g$y, g$z), c(length(x), length(x), length(x)))\n")


def _volume():
    x = np.linspace(-2, 2, 50)
    return x, nmix3(*np.meshgrid(x, x, x, indexing="ij"), 0.5, 0.5)


@example("image3d_nmix3", R_SETUP + "image3d(v)")
def plain():
    _, v = _volume()
    return misc3d.image3d(v, engine="none"), {}


@example("image3d_nmix3_jitter", R_SETUP + "image3d(v, jitter = TRUE)")
def jittered():
    _, v = _volume()
    return misc3d.image3d(v, jitter=True, engine="none"), {}


EXAMPLES = [plain, jittered]


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "gallery")
    out.mkdir(parents=True, exist_ok=True)
    for ex in EXAMPLES:
        scene, kwargs = ex.run()
        print(f"{ex.name}: {scene!r}")
        img = misc3d.draw_scene(scene, width=600, height=600, **kwargs)
        img.save(str(out / f"{ex.name}.png"))
        print(f"wrote {out / (ex.name + '.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
