"""Hostile and careless input (issue 28): infinities, runaway outputs, full disks, hostile
mesh files, files written whole or not at all."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

import misc3d
from misc3d import _misc3d as native

FORMATS = ["off", "idtf", "asy", "ply", "obj", "stl", "glb"]


def _ball(n: int = 20, dtype: type = np.float64) -> np.ndarray:
    g = np.linspace(-1, 1, n)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    return (x**2 + y**2 + z**2).astype(dtype)


def _closed_manifold(faces: np.ndarray) -> None:
    """Every undirected edge in exactly two triangles, used once in each direction."""
    f = np.asarray(faces)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    und = Counter(map(tuple, np.sort(directed, axis=1).tolist()))
    bad = [e for e, c in und.items() if c != 2]
    assert not bad, f"{len(bad)} edges not shared by exactly two triangles, e.g. {bad[:3]}"
    dirs = Counter(map(tuple, directed.tolist()))
    assert max(dirs.values()) == 1, "inconsistent winding"


def _run_child(code: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Runs ``code`` in a fresh interpreter (a hang fails the test instead of blocking it)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# -- +inf / -inf ---------------------------------------------------------------------------


INF_CHILD = """
import numpy as np, misc3d, time
g = np.linspace(-1, 1, 20)
x, y, z = np.meshgrid(g, g, g, indexing="ij")
for dt in (np.float64, np.float32):
    v = (x**2 + y**2 + z**2).astype(dt)
    v[::7, ::7, ::7] = np.inf
    t = time.perf_counter()
    m = misc3d.contour3d(v, 0.5, engine="none", smooth=1)
    assert time.perf_counter() - t < 5
    assert len(m.faces) > 1000
print("ok")
"""


def test_inf_volume_does_not_hang() -> None:
    """Failed on main: the child was killed by the timeout (contour3d never returned)."""
    try:
        r = _run_child(INF_CHILD, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("contour3d on a volume holding +inf did not return within 60 s")
    assert r.returncode == 0 and "ok" in r.stdout, r.stderr


def _inf_ball(dtype: type = np.float64) -> np.ndarray:
    v = _ball(20, dtype)
    v[::7, ::7, ::7] = np.inf
    return v


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_inf_mesh_is_finite_closed_and_deterministic(dtype: type) -> None:
    v = _inf_ball(dtype)
    # the infinite voxels inside the ball are above the level: they make little closed
    # surfaces of their own, which end at the finite neighbours' grid points
    g64 = np.linspace(-1, 1, 20)
    m = misc3d.contour3d(v, 0.5, x=g64, y=g64, z=g64, engine="none")
    assert np.isfinite(m.vertices).all() and np.isfinite(m.normals).all()
    assert m.vertices.min() >= -1 - 1e-6 and m.vertices.max() <= 1 + 1e-6
    _closed_manifold(m.faces)
    again = misc3d.contour3d(v, 0.5, x=g64, y=g64, z=g64, engine="none")
    assert np.array_equal(m.vertices, again.vertices) and np.array_equal(m.faces, again.faces)
    # no vertex lies inside an edge with an infinite end: it sits at the finite end
    g = np.linspace(-1, 1, 20).astype(np.float32)
    step = float(g[1] - g[0])
    vx = m.vertices
    for p in np.argwhere(np.isinf(v)):
        c = g[p]
        for a in range(3):
            o = [b for b in range(3) if b != a]
            on_line = (np.abs(vx[:, o] - c[o]) < 1e-6).all(axis=1)
            inside = np.abs(vx[:, a] - c[a])
            bad = on_line & (inside > 1e-6) & (inside < step - 1e-6)
            assert not bad.any(), (p, vx[bad])


def test_inf_values_meaning_matches_numpy_comparisons() -> None:
    """+inf is above every finite level, -inf below: the same cells are cut as for huge
    finite stand-ins, and the vertices move to the finite ends."""
    v = _ball(12)
    w = v.copy()
    v[5, 5, 5] = np.inf  # inside the ball, above the level
    v[0, 0, 0] = -np.inf  # outside, below
    w[5, 5, 5] = 1e300
    w[0, 0, 0] = -1e300
    a = misc3d.contour3d(v, 0.5, engine="none")
    b = misc3d.contour3d(w, 0.5, engine="none")
    assert a.faces.shape == b.faces.shape and np.array_equal(a.faces, b.faces)
    np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)


def test_nan_beside_inf_and_minus_inf() -> None:
    v = _ball(16)
    v[4:6, 4:6, 4:6] = np.inf
    v[6, 4:6, 4:6] = np.nan
    v[10, 10, 10] = -np.inf
    m = misc3d.contour3d(v, 0.3, engine="none")
    assert np.isfinite(m.vertices).all() and len(m.faces) > 0
    # level across -inf and +inf ends: the vertex is the edge's middle
    e = np.zeros((2, 2, 2))
    e[0] = -np.inf
    e[1] = np.inf
    t = misc3d.contour3d(e, 0.0, engine="none")
    assert np.isfinite(t.vertices).all()
    np.testing.assert_allclose(t.vertices[:, 0], 0.5)


def test_inf_level_is_refused() -> None:
    for lev in (np.inf, -np.inf):
        with pytest.raises(ValueError, match="level: must be finite"):
            misc3d.contour3d(_ball(8), lev, engine="none")


def test_inf_from_mask_function_and_colour_function_and_engines() -> None:
    v = _inf_ball()
    g = np.linspace(-1, 1, 20)

    def mask(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.where(x > 0.5, np.inf, 1.0)  # inf is true

    def colour(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> list[str]:
        return ["red" if t > 0 else "blue" for t in x]

    m = misc3d.contour3d(v, 0.5, x=g, y=g, z=g, mask=mask, color=colour, engine="none")
    assert np.isfinite(m.vertices).all() and len(m.faces) > 0
    f = misc3d.contour3d(lambda x, y, z: np.where(x > 0.9, np.inf, x * x + y * y + z * z),
                         0.5, x=g, y=g, z=g, engine="none")  # fmt: skip
    _closed_manifold(f.faces)
    img = misc3d.contour3d(v, 0.5, engine="standard", color=colour, width=64, height=64, smooth=1)
    a = np.asarray(img.to_numpy())
    assert a.shape == (64, 64, 4) and (a[..., :3] < 250).any()


# -- runaway outputs -------------------------------------------------------------------------


def test_many_levels_refused_with_memory_error() -> None:
    """Failed on main: 100 000 levels grew to 6.3 GB and ended in a PanicException (here,
    under a 200 MiB limit, main has no set_output_limit at all)."""
    v = _ball(20)
    old = misc3d.set_output_limit(200 << 20)
    try:
        with pytest.raises(MemoryError, match=r"level: .*100000 levels.*estimate.*limit"):
            misc3d.contour3d(v, np.linspace(0.01, 2.9, 100_000), engine="none")
        # a few levels of the same volume are fine
        ms = misc3d.contour3d(v, [0.3, 0.6], engine="none")
        assert len(ms) == 2
    finally:
        misc3d.set_output_limit(old)
    assert misc3d.get_output_limit() == old


def test_limit_is_raised_for_a_block_and_estimate_is_exact() -> None:
    v = _ball(20)
    levels = np.linspace(0.1, 2.0, 50)
    count = native.contour_vertex_count(v, levels)
    meshes = misc3d.contour3d(v, levels, engine="none")
    assert count == sum(len(m.vertices) for m in meshes)
    with misc3d.output_limit(1 << 20):
        with pytest.raises(MemoryError, match="level:"):
            misc3d.contour3d(v, levels, engine="none")
        with misc3d.output_limit(1 << 34):
            assert len(misc3d.contour3d(v, levels, engine="none")) == 50
    with pytest.raises(ValueError, match="nbytes"):
        misc3d.set_output_limit(-5)


def test_builders_refuse_runaway_sizes() -> None:
    with pytest.raises(MemoryError, match="n: .*1000000 x 1000000"):
        misc3d.parametric3d(np.cos, np.sin, lambda u, v: u, umin=0, umax=1, vmin=0, vmax=1,
                            n=1_000_000, engine="none")  # fmt: skip
    big = np.zeros(300_000)
    with pytest.raises(MemoryError, match="x, y: "):
        misc3d.surface_triangles(big.cumsum() + np.arange(300_000), np.arange(300_000.0),
                                 lambda x, y: x + y)  # fmt: skip
    with misc3d.output_limit(1 << 20):
        with pytest.raises(MemoryError, match="v: up to 64000 points"):
            misc3d.image3d(_ball(40), engine="none")
        # one large picture from draw_scene was refused before; a screenshot is too
        # (Viewer.screenshot checks before it talks to the viewer)


# -- full disks and devices ------------------------------------------------------------------


def _mesh() -> misc3d.Triangles3D:
    return misc3d.contour3d(_ball(16), 0.5, engine="none", color="red")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("fmt", FORMATS)
def test_full_disk_raises_oserror_with_path(fmt: str) -> None:
    """Failed on main: export_scene to /dev/full returned as if written, for all seven."""
    with pytest.raises(OSError, match="/dev/full"):
        misc3d.export_scene(_mesh(), "/dev/full", format=fmt)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
def test_image_save_to_full_disk_raises(tmp_path: Path) -> None:
    """A link to /dev/full is written through (in place, never replaced) and fails loudly."""
    img = misc3d.draw_scene(_mesh(), engine="standard", width=32, height=32)
    link = tmp_path / "full.png"
    link.symlink_to("/dev/full")
    with pytest.raises(OSError, match="No space left"):
        img.save(link)
    assert link.is_symlink() and _leftovers(tmp_path) == []
    with pytest.raises(OSError, match="/dev/full"):
        native.write_file("/dev/full", b"x" * 100)


# -- hostile files in misc3d-view ------------------------------------------------------------


def test_view_refuses_negative_ply_index(tmp_path: Path) -> None:
    """Failed on main: the index was clamped to 0 and the file opened (exit 0)."""
    p = tmp_path / "neg.ply"
    p.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"
    )
    r = subprocess.run(
        [sys.executable, "-W", "ignore::RuntimeWarning", "-m", "misc3d.view", str(p), "--screenshot", str(tmp_path / "n.png")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "out of range" in lines[0] and "neg.ply" in lines[0], r.stderr
    assert not (tmp_path / "n.png").exists()


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("big.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                    "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
        ("neg.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"),
        ("big.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
        ("huge.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n18446744073709551615 0 1 2\n"),
        ("counts.off", "OFF\n99999999999999 1 0\n0 0 0\n"),
        ("big.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
    ],
)  # fmt: skip
def test_view_refuses_out_of_range_indices(tmp_path: Path, name: str, text: str) -> None:
    p = tmp_path / name
    p.write_text(text)
    r = subprocess.run(
        [sys.executable, "-W", "ignore::RuntimeWarning", "-m", "misc3d.view", str(p), "--screenshot", str(tmp_path / "n.png")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1 and "panicked" not in r.stderr, r.stderr


# -- files whole or absent -------------------------------------------------------------------


def _leftovers(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.name.endswith(".tmp"))


@pytest.mark.parametrize("fmt", FORMATS)
def test_export_replaces_atomically(tmp_path: Path, fmt: str) -> None:
    target = tmp_path / f"scene.{fmt}"
    target.write_bytes(b"previous")
    os.chmod(target, 0o640)
    misc3d.export_scene(_mesh(), target)
    assert target.read_bytes() != b"previous" and len(target.read_bytes()) > 100
    assert (target.stat().st_mode & 0o777) == 0o640  # a replaced file keeps its mode
    assert _leftovers(tmp_path) == []
    # a colour function that raises: the exception comes out, the old file stays
    before = target.read_bytes()

    def bad(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        raise ZeroDivisionError("colour function failed")

    with pytest.raises(ZeroDivisionError):
        misc3d.export_scene(misc3d.contour3d(_ball(8), 0.5, color=bad, engine="none"), target)
    assert target.read_bytes() == before and _leftovers(tmp_path) == []


EFBIG_CHILD = """
import os, resource, sys, numpy as np, misc3d
d = sys.argv[1]
g = np.linspace(-1, 1, 40)
x, y, z = np.meshgrid(g, g, g, indexing="ij")
m = misc3d.contour3d(x**2 + y**2 + z**2, 0.5, engine="none", color="red")
for fmt in %r:
    t = os.path.join(d, "s." + fmt)
    with open(t, "wb") as fh:
        fh.write(b"previous")
    resource.setrlimit(resource.RLIMIT_FSIZE, (20000, resource.RLIM_INFINITY))
    try:
        misc3d.export_scene(m, t)
    except OSError as e:
        assert t in str(e) or "s." in str(e), e
        print(fmt, "refused")
    else:
        print(fmt, "written", os.path.getsize(t))
    resource.setrlimit(resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
    with open(t, "rb") as fh:
        assert fh.read() == b"previous", fmt
    left = [n for n in os.listdir(d) if n.endswith(".tmp")]
    assert not left, left
print("ok")
"""


def test_file_size_limit_leaves_previous_file(tmp_path: Path) -> None:
    """RLIMIT_FSIZE (a disk that fills): OSError, the previous file, no temporary file."""
    r = subprocess.run(
        [sys.executable, "-c", EFBIG_CHILD % (FORMATS,), str(tmp_path)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0 and "ok" in r.stdout, r.stdout + r.stderr
    assert r.stdout.count("refused") == len(FORMATS), r.stdout


SIGINT_CHILD = """
import os, sys, numpy as np, misc3d
d = sys.argv[1]
g = np.linspace(-1, 1, 120)
x, y, z = np.meshgrid(g, g, g, indexing="ij")
m = misc3d.contour3d(x**2 + y**2 + z**2, 0.5, engine="none", color="red")
t = os.path.join(d, "s.ply")
misc3d.export_scene(m, t)
print("ready", flush=True)
n = 0
try:
    while True:
        misc3d.export_scene(m, t)
        n += 1
except KeyboardInterrupt:
    print("interrupted", n, flush=True)
"""


def test_ctrl_c_during_writes_leaves_a_whole_file(tmp_path: Path) -> None:
    ref = tmp_path / "ref"
    ref.mkdir()
    p = subprocess.Popen(
        [sys.executable, "-c", SIGINT_CHILD, str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "ready"
    whole = (tmp_path / "s.ply").read_bytes()
    import time

    time.sleep(0.7)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert "interrupted" in out, err
    assert (tmp_path / "s.ply").read_bytes() == whole
    assert _leftovers(tmp_path) == []


@pytest.mark.parametrize("fmt", ["ply", "off", "stl"])
def test_non_regular_targets_are_written_in_place(tmp_path: Path, fmt: str) -> None:
    """A pipe target (as /dev/stdout is in a pipeline): written in place, not replaced."""
    fifo = tmp_path / f"pipe.{fmt}"
    os.mkfifo(fifo)
    reader = subprocess.Popen(["cat", str(fifo)], stdout=subprocess.PIPE)
    misc3d.export_scene(_mesh(), fifo)
    data, _ = reader.communicate(timeout=30)
    expect = tmp_path / f"file.{fmt}"
    misc3d.export_scene(_mesh(), expect)
    assert data == expect.read_bytes()
    assert fifo.is_fifo() and _leftovers(tmp_path) == []


def test_export_to_dev_stdout_in_a_child() -> None:
    code = """
    import numpy as np, misc3d
    g = np.linspace(-1, 1, 10)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    misc3d.export_scene(misc3d.contour3d(x*x + y*y + z*z, 0.5, engine="none"), "/dev/stdout",
                        format="off")
    """
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       timeout=60)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(b"OFF\n") and len(r.stdout) > 1000


def test_image_save_whole_or_absent(tmp_path: Path) -> None:
    img = misc3d.draw_scene(_mesh(), engine="standard", width=40, height=40)
    t = tmp_path / "pic.png"
    t.write_bytes(b"previous")
    img.save(t)
    assert t.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and _leftovers(tmp_path) == []
    # the folder is read-only: the old file stays, the error names the path
    os.chmod(tmp_path, 0o500)
    try:
        if os.geteuid() != 0:
            with pytest.raises(PermissionError, match="pic.png"):
                img.save(t)
    finally:
        os.chmod(tmp_path, 0o700)
    with pytest.raises(OSError, match="nowhere"):
        img.save(tmp_path / "nowhere" / "x.png")
    assert not (tmp_path / "nowhere").exists()
    svg = tmp_path / "pic.svg"
    misc3d.draw_scene(_mesh(), engine="standard", width=40, height=40, file=str(svg))
    assert svg.read_text().lstrip().startswith("<")



def test_runaway_smoothing_is_refused() -> None:
    """Failed on main: smooth=20 splits each triangle into 4**19 and ran until killed."""
    code = """
    import numpy as np, misc3d
    g = np.linspace(-1, 1, 10)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    m = misc3d.contour3d(x*x + y*y + z*z, 0.5, engine="none", smooth=20)
    try:
        misc3d.draw_scene(m, engine="standard", width=32, height=32)
    except MemoryError as e:
        assert str(e).startswith("smooth: "), e
        print("refused")
    """
    try:
        r = _run_child(code, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("draw_scene with smooth=20 did not return within 60 s")
    assert "refused" in r.stdout, r.stderr


def test_huge_slices_picture_is_refused() -> None:
    """Found by the hostile sweep; failed on main: slices3d(width=2**31) aborted the process
    ("memory allocation of 922337200249503744 bytes failed")."""
    code = """
    import numpy as np, misc3d
    for kw in ({"width": 2**31}, {"scale": 1e9}, {"width": 0}):
        try:
            misc3d.slices3d(np.zeros((6, 6, 6)), engine="standard", **kw)
        except ValueError as e:
            assert "[1, 16384]" in str(e), e
            print("refused", list(kw)[0])
    """
    r = _run_child(code, timeout=60)
    assert r.returncode == 0 and r.stdout.count("refused") == 3, r.stderr[-500:]


def test_screenshot_types(tmp_path: Path) -> None:
    """From issue 29, failed on main: --screenshot x.jpg failed and left a 0-byte x.jpg. Now
    JPEG is written; an unsupported type is refused before anything touches the disk."""
    mesh = tmp_path / "ball.ply"
    misc3d.export_scene(_mesh(), mesh)
    env = {**os.environ, "MISC3D_VIEW": "offscreen"}
    bad = tmp_path / "x.gif"
    r = subprocess.run(
        [sys.executable, "-W", "ignore::RuntimeWarning", "-m", "misc3d.view", str(mesh),
         "--screenshot", str(bad)], capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert r.returncode == 2 and "unsupported picture type" in r.stderr, r.stderr
    assert not bad.exists()
    jpg = tmp_path / "x.jpg"
    r = subprocess.run(
        [sys.executable, "-W", "ignore::RuntimeWarning", "-m", "misc3d.view", str(mesh),
         "--size", "64x48", "--screenshot", str(jpg)], capture_output=True, text=True,
        timeout=120, env=env,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    from PIL import Image as PILImage

    with PILImage.open(jpg) as im:
        assert im.format == "JPEG" and im.size == (64, 48)
    assert _leftovers(tmp_path) == []
    with pytest.raises(ValueError, match="unsupported picture type"):
        misc3d.Viewer.screenshot(None, tmp_path / "s.bmp")  # type: ignore[arg-type]
    assert not (tmp_path / "s.bmp").exists()
