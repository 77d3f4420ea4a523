"""Sphinx configuration of misc3d's documentation (``python -m sphinx -W -n docs docs/_build/html``).

Sphinx with numpydoc: the docstrings are numpydoc already, as in numpy, scikit-image and
PyVista, whose habits the package follows; MyST lets the prose pages be Markdown. Nitpicky mode
with warnings as errors makes a broken cross-reference fail the build. The build is offline (no
intersphinx: the machines reach no documentation hosts), so references to other packages'
objects are written as plain literals and the few that autodoc generates are ignored below.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import misc3d

project = "misc3d"
author = "the misc3d developers"
copyright = "2026, the misc3d developers"  # noqa: A001
release = misc3d.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_typehints = "none"  # the numpydoc sections carry the types
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
# Every parameter and return value of the public functions is documented (the classes' own
# members document theirs in prose).
numpydoc_validation_checks = {"PR01", "RT01"}
numpydoc_validation_exclude = {r"\.(Triangles3D|Points3D|Image|Viewer|Material)\.\w+$"}
templates_path = ["_templates"]

nitpicky = True
# Objects of Python and of other packages: no intersphinx inventory is reachable offline.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|matplotlib|PIL|trimesh|pyvista|meshio|dask|zarr|xarray|anywidget|ipywidgets|os|pathlib|collections\.abc|typing)(\..*)?"),
    (r"py:.*", r"(int|float|str|bool|bytes|object|None|list|tuple|dict|callable|Callable|Sequence|ArrayLike|NDArray|Any|PathLike)"),
]

html_theme = "pydata_sphinx_theme"
html_title = f"misc3d {release}"
html_static_path: list[str] = []
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}


def _gallery(app: object) -> None:
    """Renders the gallery (``examples/gallery.py``) into ``docs/gallery/`` before reading."""
    docs = Path(__file__).resolve().parent
    if os.environ.get("MISC3D_DOCS_GALLERY") == "0":  # scripts/docs.sh's broken-reference check
        (docs / "gallery").mkdir(exist_ok=True)
        (docs / "gallery" / "index.md").write_text("# Gallery\n\n(not built)\n")
        return
    sys.path.insert(0, str(docs.parent / "examples"))
    import gallery  # examples/gallery.py, importable only once its folder is on sys.path

    if gallery.main(["gallery", str(docs / "gallery")]) != 0:
        raise RuntimeError("the gallery failed: see the output above")


def setup(app: object) -> dict[str, bool]:
    """Sphinx hook: the gallery is built before the sources are read."""
    app.connect("builder-inited", _gallery)  # type: ignore[attr-defined]
    return {"parallel_read_safe": True}
