"""Where Debian's Chromium is and how this machine must start it (design.md).

The benchmarks and the browser tests (`tests.support.chromium`) both start it so.
"""

from __future__ import annotations

CHROMIUM = "/usr/bin/chromium"
# Headless, no sandbox (root), no network chatter (the network here is closed),
# WebGL in software.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 800, "height": 600}
