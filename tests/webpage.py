"""Headless Chromium for the browser viewer's tests: Debian's ``chromium`` and
``chromium-driver`` through Selenium, WebGL2 on SwiftShader (no GPU, no network)."""

from __future__ import annotations

import base64
import io
import os
import shutil
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

CHROMIUM = os.environ.get("MISC3D_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("MISC3D_CHROMEDRIVER", "/usr/bin/chromedriver")

CHROME_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--force-device-scale-factor=1",
    "--disable-gpu-sandbox",
    "--window-size=900,900",
]


def start_chromium(extra: list[str] | None = None) -> Any:
    """A Selenium driver on headless Chromium (raises if Chromium is not installed: the tests
    need it, ``scripts/install-system-deps.sh`` installs it)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for exe in (CHROMIUM, CHROMEDRIVER):
        if not (os.path.exists(exe) or shutil.which(exe)):
            raise RuntimeError(
                f"{exe} not found: install Debian's chromium and chromium-driver "
                "(scripts/install-system-deps.sh)"
            )
    opts = webdriver.ChromeOptions()
    for a in CHROME_FLAGS + (extra or []):
        opts.add_argument(a)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    # a loaded CI machine can take minutes for a big page under software WebGL
    driver.command_executor.client_config.timeout = 600
    driver.set_script_timeout(300)
    return driver


def decode_png(data_url: str) -> NDArray[np.uint8]:
    from PIL import Image

    raw = base64.b64decode(data_url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(raw)).convert("RGBA"))


def wait_for(driver: Any, script: str, timeout: float = 60.0) -> Any:
    """Polls ``script`` (a JS expression) until it is truthy; returns its value."""
    t0 = time.time()
    while True:
        v = driver.execute_script(f"try {{ return ({script}); }} catch (e) {{ return null; }}")
        if v:
            return v
        if time.time() - t0 > timeout:
            logs = [e for e in driver.get_log("browser") if e.get("level") != "DEBUG"][-5:]
            raise TimeoutError(f"browser: {script!r} not true after {timeout} s; console: {logs}")
        time.sleep(0.1)


def open_page(driver: Any, path: str, size: int = 400) -> None:
    """Loads an exported page and sizes its viewer to ``size`` x ``size`` CSS pixels."""
    driver.get("file://" + os.path.abspath(path))
    wait_for(driver, "globalThis.misc3dViewers && misc3dViewers.length && misc3dViewers[0].frames > 0")
    driver.execute_script(
        "const v = misc3dViewers[0]; v.box.style.width = arguments[0] + 'px';"
        "v.box.style.height = arguments[0] + 'px'; v.resize(); v.drawNow();",
        size,
    )
    wait_for(driver, f"misc3dViewers[0].canvas.width === {size}")


def shot(driver: Any) -> NDArray[np.uint8]:
    """The first viewer's picture (WebGL canvas with labels over it) as RGBA."""
    return decode_png(driver.execute_script("return misc3dViewers[0].screenshot();"))


def messages(driver: Any) -> list[str]:
    return list(driver.execute_script("return misc3dViewers[0].messages;"))


def mask(rgba: NDArray[np.uint8], bg: tuple[int, int, int] = (255, 255, 255)) -> NDArray[np.bool_]:
    """Pixels that differ from the background by more than 8/255 in some channel."""
    d = np.abs(rgba[..., :3].astype(np.int16) - np.array(bg, dtype=np.int16)).max(axis=-1)
    return d > 8


def compare(a: NDArray[np.uint8], b: NDArray[np.uint8]) -> dict[str, float]:
    """Silhouette IoU and colour differences (0-255) of two pictures on white."""
    ma, mb = mask(a), mask(b)
    inter = float((ma & mb).sum())
    union = float((ma | mb).sum())
    both = ma & mb
    diff = np.abs(a[..., :3].astype(np.float64) - b[..., :3].astype(np.float64))
    return {
        "iou": inter / union if union else 1.0,
        "mean_diff": float(diff[both].mean()) if both.any() else 0.0,
        "mean_color_a": a[ma][:, :3].astype(np.float64).mean(axis=0).tolist() if ma.any() else [0, 0, 0],
        "mean_color_b": b[mb][:, :3].astype(np.float64).mean(axis=0).tolist() if mb.any() else [0, 0, 0],
        "coverage_a": float(ma.mean()),
        "coverage_b": float(mb.mean()),
    }
