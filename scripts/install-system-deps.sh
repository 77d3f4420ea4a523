#!/usr/bin/env bash
# System packages the tests need on a fresh Debian machine: Mesa's Vulkan CPU driver
# (lavapipe) for the headless viewer, Xvfb for the windowed test, winit's X11 libraries,
# xwd/ImageMagick for X screenshots, and headless Chromium with its WebDriver for the browser
# viewer's tests (WebGL2 on SwiftShader). Idempotent; needs root (or sudo).
set -euo pipefail
pkgs=(libvulkan1 mesa-vulkan-drivers xvfb xauth libx11-xcb1 libxcursor1 libxrandr2 libxi6
      libxkbcommon-x11-0 x11-apps imagemagick fonts-dejavu-core libcairo2 chromium chromium-driver)
missing=()
for p in "${pkgs[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
