"""The installed package stands alone: one version everywhere, a stripped native library, no
data it does not read, type stubs that match the native module, and a repository whose tests
read nothing from outside it."""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import misc3d
from misc3d import _misc3d

PKG = Path(misc3d.__file__).resolve().parent
ROOT = Path(__file__).resolve().parents[1]


def _console_script(name: str) -> str:
    """The console script installed beside this interpreter (the wheel's), else on PATH."""
    here = Path(sys.executable).parent / name
    found = str(here) if here.exists() else shutil.which(name)
    assert found, f"{name} is not installed"
    return found


def test_versions_agree() -> None:
    v = misc3d.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", v), v
    mod = subprocess.run([sys.executable, "-m", "misc3d", "--version"], capture_output=True,
                         text=True, timeout=60, check=True)
    assert mod.stdout.strip() == f"misc3d {v}"
    view = subprocess.run([_console_script("misc3d-view"), "--version"], capture_output=True,
                          text=True, timeout=60, check=True)
    assert view.stdout.strip() == f"misc3d-view {v}"
    # and the one source: the workspace's Cargo.toml, when the sources are beside the tests
    cargo = (ROOT / "Cargo.toml").read_text()
    assert re.search(rf'^version = "{re.escape(v)}"$', cargo, re.M)


def _elf_sections(path: Path) -> list[str]:
    """The section names of a 64-bit little-endian ELF file."""
    data = path.read_bytes()
    assert data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1, "not a 64-bit LE ELF"
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    def header(i: int) -> tuple[int, int, int]:
        name, _type, _flags, _addr, offset, size = struct.unpack_from("<IIQQQQ", data, shoff + i * shentsize)
        return name, offset, size
    _, stroff, strsize = header(shstrndx)
    strtab = data[stroff : stroff + strsize]
    names = []
    for i in range(shnum):
        n = header(i)[0]
        names.append(strtab[n : strtab.index(b"\0", n)].decode())
    return names


def test_native_library_is_stripped_and_abi3() -> None:
    lib = Path(_misc3d.__file__)
    assert lib.name.endswith(".abi3.so"), f"not a stable-ABI build: {lib.name}"
    sections = _elf_sections(lib)
    assert ".text" in sections
    leftovers = [s for s in sections if s == ".symtab" or s.startswith(".debug")]
    assert not leftovers, f"{lib.name} is not stripped: {leftovers}"


def test_package_holds_only_what_it_reads() -> None:
    files = {p.relative_to(PKG).as_posix() for p in PKG.rglob("*")
             if p.is_file() and "__pycache__" not in p.parts}
    data = {f for f in files if f.startswith("data/")}
    assert data == {"data/quakes.csv", "data/teapot_triangles.csv", "data/teapot_vertices.csv",
                    "data/volcano.csv"}
    # the browser viewer's ES modules (read by the notebook widget and the HTML export)
    static = {f for f in files if f.startswith("_static/")}
    assert static == {"_static/misc3d.js", "_static/slices.js"}
    other = {f for f in files - data - static
             if not f.endswith((".py", ".pyi", ".so")) and f != "py.typed"}
    assert not other, f"files the package does not read: {sorted(other)}"
    assert "_misc3d.pyi" in files and "py.typed" in files
    # every data file is read by misc3d.datasets
    assert len(misc3d.datasets.teapot()) == 3751
    assert misc3d.datasets.volcano().shape == (87, 61)
    assert len(misc3d.datasets.quakes()["mag"]) == 1000


def test_console_script_screenshot_on_lavapipe(tmp_path: Path) -> None:
    exe = _console_script("misc3d-view")
    env = {**os.environ, "MISC3D_VIEW": "offscreen"}
    info = subprocess.run([exe, "--info", "--offscreen"], capture_output=True, text=True,
                          timeout=120, env=env)
    assert info.returncode == 0, info.stderr
    assert "Vulkan" in info.stdout and "Cpu" in info.stdout, info.stdout
    mesh = tmp_path / "teapot.ply"
    misc3d.export_scene(misc3d.datasets.teapot(), mesh)
    png = tmp_path / "shot.png"
    r = subprocess.run([exe, str(mesh), "--size", "96x80", "--screenshot", str(png)],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    a = _misc3d.png_decode(png.read_bytes())
    assert a.shape == (80, 96, 4)
    red = (a[..., 0] > 100) & (a[..., 1] < 60) & (a[..., 2] < 60)
    assert 0.05 < red.mean() < 0.9, f"red teapot pixels: {red.mean():.3f}"


def _stubtest(mypypath: Path | None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    if mypypath is not None:
        env["MYPYPATH"] = str(mypypath)
    return subprocess.run([sys.executable, "-m", "mypy.stubtest", "misc3d._misc3d",
                           "--mypy-config-file", os.devnull],
                          capture_output=True, text=True, timeout=600, env=env)


def test_stubs_match_the_native_module_and_a_broken_one_fails(tmp_path: Path) -> None:
    good = _stubtest(None)
    assert good.returncode == 0, good.stdout + good.stderr
    # The same stubs with one parameter renamed must fail.
    stubs = tmp_path / "stubs" / "misc3d"
    stubs.mkdir(parents=True)
    (stubs / "__init__.pyi").write_text("")
    src = (PKG / "_misc3d.pyi").read_text()
    broken = src.replace("def mesh_area(vertices: _F64,", "def mesh_area(verts: _F64,")
    assert broken != src
    (stubs / "_misc3d.pyi").write_text(broken)
    bad = _stubtest(tmp_path / "stubs")
    assert bad.returncode != 0
    assert "mesh_area" in bad.stdout, bad.stdout


def test_tests_read_nothing_outside_the_repository() -> None:
    outside = ("MISC3D_" + "SHARED", "/" + "shared/", '"' + 'shared"')
    for p in sorted((ROOT / "tests").glob("*.py")) + sorted((ROOT / "examples").glob("*.py")):
        text = p.read_text()
        found = [s for s in outside if s in text]
        assert not found, f"{p.name} reads outside the repository: {found}"
    ref = ROOT / "tests" / "reference"
    assert (ref / "misc3d-r.json").is_file()
    assert len(list((ref / "images").glob("*.png"))) == 44
