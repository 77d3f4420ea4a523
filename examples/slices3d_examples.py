"""The examples of misc3d's slices3d help page, drawn by the standard engine.

Usage: ``python examples/slices3d_examples.py [OUTDIR]`` (default ``gallery``) writes one PNG per
example. Example 2 of the help page reads AnalyzeFMRI's ``standard.img`` and ``z-map.img``, which
are not available here: a synthetic phantom stands in (a head-like ellipsoid anatomy with a
brighter cortex shell and ventricles, plus an activation blob as the z-map).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import misc3d
from _common import example, nmix3


def _nmix3_volume():
    """The manual's 40^3 array of nmix3 over [-2, 2]^3."""
    x = np.linspace(-2, 2, 40)
    return nmix3(*np.meshgrid(x, x, x, indexing="ij"), 0.5, 0.5)


@example("slices3d_ex1_nmix3",
         "x <- seq(-2, 2, len=40); g <- expand.grid(x = x, y = x, z = x)\n"
         "v <- array(nmix3(g$x, g$y, g$z, .5, .5), c(40, 40, 40))\n"
         'slices3d(vol1=v, main="View of a mixture of three tri-variate normals", '
         "col1=heat.colors(256))")
def ex1():
    return misc3d.slices3d(vol1=_nmix3_volume(), main="View of a mixture of three tri-variate normals",
                           col1=misc3d.heat_colors(256), engine="standard")


def phantom(n=(64, 64, 40), spacing=(3.0, 3.0, 4.0)):
    """A synthetic 'standard.img' (anatomy) and 'z-map.img' (4D, one volume) in voxel space."""
    ax = [(np.arange(k) - (k - 1) / 2) * s for k, s in zip(n, spacing)]
    x, y, z = np.meshgrid(*ax, indexing="ij")
    r = np.sqrt((x / 80) ** 2 + (y / 95) ** 2 + (z / 70) ** 2)
    anat = np.where(r < 1, 4000 + 3000 * np.clip((r - 0.75) / 0.25, 0, 1), 0.0)
    vent = ((x / 18) ** 2 + (y / 35) ** 2 + ((z - 5) / 20) ** 2) < 1
    anat[vent] = 1500
    rng = np.random.default_rng(0)
    anat = (anat + rng.normal(0, 150, anat.shape) * (r < 1)).astype(np.int16)
    zmap = 4.5 * np.exp(-(((x - 35) / 14) ** 2 + ((y + 20) / 14) ** 2 + ((z - 15) / 12) ** 2))
    zmap += 3.5 * np.exp(-(((x + 30) / 10) ** 2 + ((y - 30) / 12) ** 2 + ((z + 5) / 10) ** 2))
    zmap += rng.normal(0, 0.4, zmap.shape)
    return anat[..., None], zmap[..., None], spacing


@example("slices3d_ex2_fmri_overlay",
         'temp <- f.read.analyze.volume("standard.img")\n'
         'z <- f.read.analyze.volume("z-map.img")\n'
         "slices3d(vol1=temp, vol2=z[,,,1], rlim2=c(2,Inf), col2=heat.colors(20),\n"
         '         main="Regions above threshold values.")\n'
         "(synthetic phantom in place of AnalyzeFMRI's data)")
def ex2():
    temp, z, spacing = phantom()
    return misc3d.slices3d(vol1=temp, vol2=z[:, :, :, 0], rlim2=(2, np.inf),
                           col2=misc3d.heat_colors(20), main="Regions above threshold values.",
                           spacing=spacing, index=(43, 25, 24, 0), engine="standard")


@example("slices3d_seed_keywords",
         'slices3d(v, main="view of a mixture of three tri-variate normals", col=heat.colors(256))\n'
         "(the 0.4-1 manual's keywords; layout = \"clockwise\")")
def seed():
    return misc3d.slices3d(vol=_nmix3_volume(), main="view of a mixture of three tri-variate normals",
                           col=misc3d.heat_colors(256), layout="clockwise", engine="standard")


EXAMPLES = [ex1, ex2, seed]


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "gallery")
    out.mkdir(parents=True, exist_ok=True)
    for ex in EXAMPLES:
        img = ex.run()
        img.save(str(out / f"{ex.name}.png"))
        print(f"wrote {out / (ex.name + '.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
