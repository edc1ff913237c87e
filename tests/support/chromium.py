"""Debian's Chromium and its arguments for the browser tests: `benchmarks._chromium`."""

from __future__ import annotations

from benchmarks._chromium import CHROMIUM, CHROMIUM_ARGS, VIEWPORT

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "VIEWPORT"]
