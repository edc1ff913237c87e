"""`serve --record`: start the real server, open a real browser tab, SIGINT, read the file."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from app.telemetry.schema import SATURATED, SIGNALS
from app.telemetry.viewer import free_port
from tests.support.chromium import CHROMIUM, CHROMIUM_ARGS, VIEWPORT
from tests.support.recordings import read_back, series

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.browser


def _wait_port(port: int, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            pytest.fail(f"serve exited early with {proc.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.2)
    pytest.fail(f"serve did not listen on {port}")


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs /usr/bin/chromium")
def test_serve_record_survives_sigint_with_a_complete_file(tmp_path: Path) -> None:
    playwright = pytest.importorskip("playwright.sync_api")
    path = tmp_path / "serve.rrd"
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", str(port), "--record", str(path)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        _wait_port(port, proc)
        with playwright.sync_playwright() as pw:
            browser = pw.chromium.launch(
                executable_path=CHROMIUM,
                args=CHROMIUM_ARGS,
            )
            page = browser.new_page(viewport=VIEWPORT)
            page.goto(f"http://127.0.0.1:{port}/?fixedDpr=0.5")
            time.sleep(4.0)  # the tab's session steps in real time meanwhile
            proc.send_signal(signal.SIGINT)
            out = proc.communicate(timeout=30)[0]
            browser.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out
    rows = read_back(path)  # readable to the end: the file was closed cleanly
    ns, p = series(rows["signals/p"])
    assert len(ns) > 1000  # seconds of samples at 1600 Hz
    assert np.all(np.diff(ns) > 0)
    for entity in (*SIGNALS, SATURATED):
        assert np.array_equal(series(rows[entity])[0], ns), entity
    assert rows["session"][0]["_static"]
