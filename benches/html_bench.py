"""The one-file HTML page (export_scene(..., "x.html")) against PyVista's Plotter.export_html
for the same UV sphere, in headless Chromium with software WebGL (SwiftShader), in one run:
page size, export time and time to first frame; then the page's frame time while turning,
1024 x 1024. The native viewer's frame time on lavapipe for the same spheres comes from
``cargo bench -p misc3d-view --bench view_frame`` (run by this script when ``--native``).

Run: ``python benches/html_bench.py [--sizes 200000,1000000] [--repeat 3] [--native]``;
results go to ``benches/results/html.md`` (see ``benches/README-html.md``).

Time to first frame is measured the same way for both pages: from ``Page.navigate`` (CDP) to
the first screenshot of the viewport whose centre pixel is no longer the background, polling
screenshots of a 16 x 16 clip at the centre. For our page the viewer's own first-frame time
(``performance.now()`` after the first frame was drawn and read back) is given too.
"""

from __future__ import annotations

import argparse
import base64
import io
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import misc3d  # noqa: E402
from webpage import start_chromium  # noqa: E402

VIEW = 1024


def sphere(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The UV sphere of crates/misc3d-view/benches/view_frame.rs (2 k^2 triangles)."""
    k = int(np.ceil(np.sqrt(n / 2)))
    th = np.pi * np.arange(k + 1) / k
    ph = 2 * np.pi * np.arange(k + 1) / k
    T, P = np.meshgrid(th, ph, indexing="ij")
    v = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    i, j = i.ravel(), j.ravel()
    idx = lambda a, b: a * (k + 1) + b  # noqa: E731
    f = np.concatenate(
        [np.stack([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)], -1),
         np.stack([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)], -1)]
    )  # fmt: skip
    return v.astype(np.float32), f.astype(np.int32)


def export_ours(v: np.ndarray, f: np.ndarray, path: str) -> float:
    t0 = time.perf_counter()
    misc3d.export_scene(misc3d.Triangles3D(v, f, color="red"), path)
    return time.perf_counter() - t0


def export_pyvista(v: np.ndarray, f: np.ndarray, path: str) -> float:
    import pyvista as pv

    pv.OFF_SCREEN = True
    faces = np.hstack([np.full((len(f), 1), 3, dtype=np.int64), f.astype(np.int64)]).ravel()
    t0 = time.perf_counter()
    mesh = pv.PolyData(v, faces)
    p = pv.Plotter(off_screen=True, window_size=(VIEW, VIEW))
    p.add_mesh(mesh, color="red")
    p.export_html(path)
    p.close()
    return time.perf_counter() - t0


def first_frame(driver, path: str, timeout: float = 120.0) -> float:
    """Seconds from navigation to the first screenshot with the mesh at the centre."""
    driver.get("about:blank")
    clip = {"x": VIEW / 2 - 8, "y": VIEW / 2 - 8, "width": 16, "height": 16, "scale": 1}
    t0 = time.perf_counter()
    driver.execute_cdp_cmd("Page.navigate", {"url": "file://" + os.path.abspath(path)})
    from PIL import Image

    while time.perf_counter() - t0 < timeout:
        try:
            shot = driver.execute_cdp_cmd("Page.captureScreenshot", {"format": "png", "clip": clip})
        except Exception:  # the page is being replaced
            time.sleep(0.02)
            continue
        a = np.asarray(Image.open(io.BytesIO(base64.b64decode(shot["data"]))).convert("RGB"))
        c = a[8, 8].astype(int)
        if c[0] > c[1] + 40 and c[0] > c[2] + 40:  # red: the sphere is drawn
            return time.perf_counter() - t0
        time.sleep(0.01)
    raise TimeoutError(f"{path}: no frame within {timeout} s")


def turning_ms(driver, frames: int = 30) -> list[float]:
    """Our page's frame times (ms) while turning, each frame drawn and read back."""
    return list(
        driver.execute_script(
            "const v = misc3dViewers[0]; const gl = v.gl; const px = new Uint8Array(4);"
            "const out = []; v.drawNow(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);"
            "for (let i = 0; i < arguments[0]; i++) { const t0 = performance.now();"
            " v.turn(4, 1); v.drawNow();"
            " gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);"
            " out.push(performance.now() - t0); } return out;",
            frames,
        )
    )


def native_frames(sizes: list[int]) -> str:
    env = dict(os.environ, MISC3D_BENCH_SIZES=",".join(map(str, sizes)),
               MISC3D_BENCH_ONLY="frames")  # fmt: skip
    r = subprocess.run(
        ["cargo", "bench", "-p", "misc3d-view", "--bench", "view_frame"],
        cwd=HERE.parent, env=env, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    return r.stdout + ("\n" + r.stderr[-2000:] if r.returncode else "")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="200000,1000000")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--native", action="store_true")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--out", default=str(HERE / "results" / "html.md"))
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    tmp = Path(tempfile.mkdtemp(prefix="misc3d-html-bench-"))
    driver = start_chromium([f"--window-size={VIEW},{VIEW}"])
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": VIEW, "height": VIEW, "deviceScaleFactor": 1, "mobile": False},
    )
    lines = []
    start = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load = os.getloadavg()
    version = driver.capabilities.get("browserVersion")
    renderer = None
    rows = []
    frame_rows = []
    for n in sizes:
        v, f = sphere(n)
        ours, theirs = str(tmp / f"ours_{n}.html"), str(tmp / f"pyvista_{n}.html")
        te_ours = export_ours(v, f, ours)
        te_pv = export_pyvista(v, f, theirs)
        s_ours, s_pv = os.path.getsize(ours), os.path.getsize(theirs)
        t_ours, t_pv, t_own = [], [], []
        for _ in range(args.repeat):  # alternate, so both see the same load
            t_ours.append(first_frame(driver, ours))
            t_own.append(driver.execute_script("return misc3dViewers[0].firstFrameMs;"))
            t_pv.append(first_frame(driver, theirs))
        first_frame(driver, ours)
        if renderer is None:
            renderer = driver.execute_script(
                "const gl = misc3dViewers[0].gl; const e = gl.getExtension("
                "'WEBGL_debug_renderer_info'); return e ? gl.getParameter(e.UNMASKED_RENDERER_WEBGL)"
                " : gl.getParameter(gl.RENDERER);"
            )
        ft = turning_ms(driver, args.frames)
        # the same with 4x MSAA, as the native viewer draws (set before the page's script)
        sid = driver.execute_cdp_cmd(
            "Page.addScriptToEvaluateOnNewDocument", {"source": "globalThis.MISC3D_MSAA = true;"}
        )["identifier"]
        first_frame(driver, ours)
        ft_msaa = turning_ms(driver, args.frames)
        driver.execute_cdp_cmd("Page.removeScriptToEvaluateOnNewDocument", {"identifier": sid})
        mo, mp = statistics.median(t_ours), statistics.median(t_pv)
        rows.append(
            f"| {len(f):,} | {s_ours / 1e6:.2f} | {s_pv / 1e6:.2f} | **{s_ours / s_pv:.2f}** | "
            f"{te_ours:.2f} | {te_pv:.2f} | {mo:.2f} ({min(t_ours):.2f}-{max(t_ours):.2f}) | "
            f"{statistics.median(t_own) / 1e3:.2f} | {mp:.2f} ({min(t_pv):.2f}-{max(t_pv):.2f}) | "
            f"**{mp / mo:.1f}x** |"
        )
        frame_rows.append(
            f"| {len(f):,} | {statistics.median(ft):.1f} | {min(ft):.1f} | "
            f"{1e3 / statistics.median(ft):.1f} | {statistics.median(ft_msaa):.1f} | "
            f"{1e3 / statistics.median(ft_msaa):.1f} |"
        )
        print(rows[-1], flush=True)
        print(frame_rows[-1], flush=True)
    driver.quit()
    lines += [
        f"# html_bench.py, {start}",
        "",
        f"Chromium {version}, WebGL renderer `{renderer}` (software), viewport {VIEW}x{VIEW}; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average at "
        f"start {load[0]:.2f}; {args.repeat} loads per page, alternating.",
        "",
        "## Page size and time to first frame (UV sphere, one colour)",
        "",
        "| triangles | ours MB | PyVista MB | size ratio | ours export s | PyVista export s | "
        "ours first frame s (range) | ours, viewer's own clock s | PyVista first frame s (range) | "
        "PyVista / ours |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        *rows,
        "",
        f"## Frame time while turning, our page (each frame drawn and read back, {args.frames} "
        "frames)",
        "",
        "| triangles | median ms (no MSAA: software WebGL, > 0.6 MP) | fastest ms | fps | "
        "median ms with 4x MSAA | fps |",
        "|---:|---:|---:|---:|---:|---:|",
        *frame_rows,
    ]
    if args.native:
        lines += ["", "## Native viewer on lavapipe (cargo bench view_frame, frames), same run", "",
                  "```", native_frames(sizes).strip(), "```"]  # fmt: skip
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
