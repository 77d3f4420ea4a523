"""``python -m misc3d``: the package's version, or the gallery hint.

``python -m misc3d --version`` prints the version (the same as ``misc3d.__version__`` and
``misc3d-view --version``: all three come from the workspace's ``Cargo.toml``).
"""

from __future__ import annotations

import argparse
import sys

from . import __version__


def main(argv: list[str] | None = None) -> int:
    """Parses ``argv`` (default ``sys.argv[1:]``) and prints what was asked for."""
    parser = argparse.ArgumentParser(
        prog="python -m misc3d",
        description="misc3d: isosurfaces, 3D scenes and slices of volumes. The interactive "
        "viewer is the misc3d-view command; the examples' gallery is examples/gallery.py.",
    )
    parser.add_argument("--version", action="version", version=f"misc3d {__version__}")
    parser.parse_args(argv)
    parser.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
