"""The raw websocket client of the viser page for the tests: `benchmarks._viser_client`."""

from __future__ import annotations

from benchmarks._viser_client import CAMERA, become_a_tab, connect, drain, gui_update, send

__all__ = ["CAMERA", "become_a_tab", "connect", "drain", "gui_update", "send"]
