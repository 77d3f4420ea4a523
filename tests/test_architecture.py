"""The package's layering (issue 27): its modules import each other in one direction only.

Read from the installed package's sources (the AST of every ``misc3d/*.py``): each module's
imports of its siblings (wherever they stand) form a graph that must have no cycle, and no
sibling is imported inside a function (an import inside a function hides a dependency that
goes the wrong way). Imports
under ``if TYPE_CHECKING:`` are for annotations only: they never run and are not edges.
Optional third-party packages (dask, zarr, anywidget, trimesh, ...) stay imported inside the
functions that need them, so ``import misc3d`` loads none of them.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import misc3d

PKG = Path(misc3d.__file__).resolve().parent
MODULES = sorted(p.stem for p in PKG.glob("*.py")) + ["_misc3d"]

#: Optional packages that ``import misc3d`` must not import.
OPTIONAL = ("dask", "zarr", "ipywidgets", "anywidget", "traitlets", "trimesh", "pyvista",
            "meshio", "matplotlib", "xarray", "tqdm", "IPython", "jupyter_ui_poll")  # fmt: skip


def _siblings(node: ast.AST) -> list[str]:
    """The package modules an ``import`` statement names (relative or ``misc3d.``)."""
    names: list[str] = []
    if isinstance(node, ast.ImportFrom):
        if node.level == 1 or (node.level == 0 and (node.module or "").split(".")[0] == "misc3d"):
            parts = (node.module or "").split(".")
            sub = parts[0] if node.level == 1 else (parts[1] if len(parts) > 1 else "")
            names += [sub] if sub else [a.name for a in node.names]
    elif isinstance(node, ast.Import):
        names += [a.name.split(".")[1] for a in node.names if a.name.startswith("misc3d.")]
    return [n for n in names if n in MODULES]


def _is_type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def scan(path: Path) -> tuple[set[str], list[str]]:
    """``(runtime sibling imports at module level, 'line: module' of imports in functions)``."""
    top: set[str] = set()
    inner: list[str] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if _is_type_checking(child):
                continue
            func = in_function or isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
            )
            for name in _siblings(child):
                if func:
                    inner.append(f"{path.name}:{child.lineno}: {name}")
                else:
                    top.add(name)
            visit(child, func)

    visit(ast.parse(path.read_text(encoding="utf-8")), False)
    return top - {path.stem}, inner


def graph() -> dict[str, set[str]]:
    """Each module's runtime imports of its siblings, at module level or in functions."""
    g = {}
    for p in PKG.glob("*.py"):
        top, inner = scan(p)
        g[p.stem] = top | {line.rsplit(": ", 1)[1] for line in inner} - {p.stem}
    return g


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``g`` as a path ``[a, b, ..., a]``, or ``None``."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(g.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state:
                found = dfs(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(g):
        if n not in state:
            found = dfs(n)
            if found:
                return found
    return None


def test_no_sibling_import_inside_a_function() -> None:
    inner = [line for p in sorted(PKG.glob("*.py")) for line in scan(p)[1]]
    assert not inner, "imports of package modules inside functions:\n" + "\n".join(inner)


def test_the_module_graph_has_no_cycle() -> None:
    cycle = find_cycle(graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_layers() -> None:
    g = graph()
    # the scene module: the data classes, below every engine
    assert g["_scene"] <= {"_misc3d", "_checks", "_colors", "_engines", "_convert"}, g["_scene"]
    # the standard engine and the viewer client depend on the scene, never on each other
    for a, b in (("_render", "view"), ("view", "_render")):
        assert b not in g[a], f"{a} imports {b}"
    for engine in ("_render", "view", "_webscene", "_widget", "_export"):
        assert "_scene" in g[engine] or "_parts" in g[engine], engine
    # one module dispatches engines: it imports no engine
    assert not g["_engines"] & {"_render", "view", "_widget", "_webscene", "_export"}


def test_the_checker_sees_a_cycle_and_a_late_import(tmp_path: Path) -> None:
    """The scan itself: a cycle and an import in a function are found."""
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    p = tmp_path / "mod.py"
    p.write_text(
        "from typing import TYPE_CHECKING\nfrom . import _colors\n"
        "if TYPE_CHECKING:\n    from ._render import Image\n"
        "def f():\n    from ._limits import check_output\n    import dask\n"
    )
    top, inner = scan(p)
    assert top == {"_colors"} and inner == ["mod.py:6: _limits"]


def test_import_misc3d_loads_no_optional_package() -> None:
    code = (
        "import sys, misc3d\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {OPTIONAL!r}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
