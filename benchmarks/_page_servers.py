"""The two servers of benchmarks/page_cost.py, each in its own process.

    python benchmarks/_page_servers.py ours|bare      (in the folder of the code to serve)

"ours": the demonstrator's `DemoServer`, imported from the current folder
(so `--repo /work/main` measures that checkout's page). "bare": a viser
server with one draggable disc, nothing else (the environment map off and
the camera straight down, as on our page); with `BARE_EXTRA=KIND:K` in its
environment, K still shapes besides (`extra_shapes`: what a node costs a
frame). Both add a probe node and then answer one command per line of stdin
with one line `@@ ...` on stdout:

    tab            wait for a browser tab whose camera has arrived -> @@ ok
    probe X        move the probe to x = X and flush -> @@ t <time.time() before the move>
    stream|still   ours: the autopilot on/off; bare: the disc circling at 30 Hz / still
    count S        ours: what a tab receives in S s of a drag (a raw websocket client,
                   no browser; see `count_messages`) -> @@ count <json>
    stop           stop the server and exit

`Child` is the benchmark's side of it.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

PROBE = "/bench/probe"
BARE_DISC = "/disc"
DISC_RADIUS = 0.012  # the bare disc, m (our tool's grab pad)
STREAM_HZ = 30.0  # the bare disc's moves while "streaming", Hz
TAB_TIMEOUT = 60.0  # s; software WebGL on 2 cores is slow to start

Command = Callable[[str], str]


def _reply(*words) -> None:
    print("@@", *words, flush=True)


def _wait(ready: Callable[[], bool]) -> str:
    end = time.monotonic() + TAB_TIMEOUT
    while not ready():
        if time.monotonic() > end:
            return "none"
        time.sleep(0.05)
    return "ok"


def serve_ours() -> tuple[object, str, Command]:
    """A DemoServer from the code of the current folder: (viser server, url, command)."""
    sys.path.insert(0, os.getcwd())
    from app.web.server.demo import DemoServer

    demo = DemoServer(port=0, verbose=False, recordings=None)

    def tab():
        return next(
            (t for t in list(demo.tabs.values()) if t.client.camera._state.image_width > 0), None
        )

    def command(word: str) -> str:
        if word == "tab":
            return _wait(lambda: tab() is not None)
        if word in ("stream", "still"):
            from app.realtime.autopilot import disengage, engage

            tab().session.call(engage if word == "stream" else disengage)
            return "ok"
        if word.startswith("count:"):
            return "count " + json.dumps(count_messages(demo, float(word[6:])))
        if word == "stop":
            demo.stop()
            return "ok"
        return "?"

    return demo.viser, demo.local_url, command


def _decode_window(raw: bytes) -> list[dict]:
    """The messages of one websocket frame of viser (zstd msgpack + binary buffers)."""
    import msgspec
    import zstandard

    size, packed = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + packed], max_output_size=size)
    return msgspec.msgpack.decode(inner)["messages"]


def count_messages(demo, seconds: float) -> dict:
    """A raw websocket client as a new tab; its hand drags the tool in a circle at 20 Hz
    (session commands, as the page's drag handler sends); what it receives meanwhile."""
    import collections

    import msgspec
    import viser
    import websockets.sync.client as ws_client

    before = set(demo.tabs)
    ws = ws_client.connect(f"ws://127.0.0.1:{demo.port}", origin=f"http://127.0.0.1:{demo.port}",
                           subprotocols=[f"viser-v{viser.__version__}"], max_size=None)  # fmt: skip
    camera = {"type": "ViewerCameraMessage", "wxyz": (1.0, 0, 0, 0), "position": (0, 0, 1.0),
              "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 800, "image_width": 1280,
              "look_at": (0, 0, 0), "up_direction": (0, 1.0, 0)}  # fmt: skip
    ws.send(msgspec.msgpack.encode(camera))
    _wait(lambda: set(demo.tabs) - before)
    session = demo.tabs[(set(demo.tabs) - before).pop()].session
    _wait(lambda: session.snapshot().sample is not None)
    p = session.snapshot().sample.p
    session.submit(lambda w: w.hand.grab(p))
    windows, kinds, nbytes, t0 = [], collections.Counter(), 0, time.monotonic()
    next_drag = t0
    while (now := time.monotonic()) < t0 + 1.0 + seconds:
        if now >= next_drag:  # the pointer on a 3 cm circle, 20 updates a second
            a, next_drag = 2.0 * (now - t0), next_drag + 0.05
            x, y = p[0] + 0.03 * math.sin(a), p[1] + 0.03 * (1 - math.cos(a))
            session.submit(lambda w, x=x, y=y: w.hand.set_target(x, y))
        try:
            raw = ws.recv(timeout=max(0.0, next_drag - now))
        except TimeoutError:
            continue
        if now < t0 + 1.0:
            continue  # the page's build and the first frames
        messages = _decode_window(raw)
        windows.append(len(messages))
        nbytes += len(raw)
        for m in messages:
            name = m.get("name") or m.get("uuid", "")[:8]
            fields = ",".join(sorted(m.get("updates") or ()))
            kinds[f"{m['type']} {name} {fields}".rstrip()] += 1
    ws.close()
    return {"windows": len(windows) / seconds, "messages": sum(windows) / seconds,
            "kB": nbytes / seconds / 1e3, "per_window": sorted(windows)[len(windows) // 2],
            "kinds": {k: n / seconds for k, n in kinds.most_common(12)}}  # fmt: skip


EXTRA_KINDS = ("rings", "discs", "onering")


def extra_shapes(scene, kind: str, k: int) -> None:
    """K still shapes the size of our targets, 16 mm apart: "rings" K line nodes of 13
    segments 1.5 px wide, "discs" K lit discs (our p_d), "onering" the K rings' segments
    in one node."""
    import numpy as np

    sys.path.insert(0, os.getcwd())  # started in the repo's folder
    from app.web.draw.shapes import ring

    rings = []
    for i in range(k):
        cx, cy = -0.08 + 0.016 * (i % 10), -0.06 + 0.03 * (i // 10)
        if kind == "discs":
            scene.add_cylinder(f"/extra/{i}", radius=0.0025, height=0.0005,
                               color=(230, 30, 30), position=(cx, cy, 0.001))  # fmt: skip
            continue
        rings.append(ring((cx, cy), 0.0025, 0.0, n=13).astype(np.float32))
    groups = [np.concatenate(rings)] if kind == "onering" and rings else rings
    for i, segments in enumerate(groups):
        scene.add_line_segments(f"/extra/{i}", segments, (60, 60, 60), thickness=1.5,
                                thickness_units="screen")  # fmt: skip


def serve_bare() -> tuple[object, str, Command]:
    """A bare viser page: one disc whose on_drag moves it to the pointer."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    server.scene.configure_environment_map(None)
    fov, extent = math.radians(30.0), 0.12
    cam = server.initial_camera
    cam.up, cam.fov = (0.0, 1.0, 0.0), fov
    cam.position, cam.look_at = (0.0, 0.0, extent / math.tan(fov / 2)), (0.0, 0.0, 0.0)
    server.scene.set_up_direction("+z")
    disc = server.scene.add_cylinder(
        BARE_DISC, radius=DISC_RADIUS, height=0.0005, color=(30, 90, 255), position=(0, 0, 0.0015)
    )

    kind, _, k = os.environ.get("BARE_EXTRA", "rings:0").partition(":")
    extra_shapes(server.scene, kind, int(k))

    @disc.on_drag
    async def _(event) -> None:
        x, y, _ = event.end_position
        if math.isfinite(x) and math.isfinite(y):
            disc.position = (x, y, 0.0015)

    streaming = threading.Event()

    def stream() -> None:
        t0 = time.perf_counter()
        while True:
            streaming.wait()
            a = math.pi * (time.perf_counter() - t0)
            disc.position = (0.03 * math.cos(a), 0.03 * math.sin(a), 0.0015)
            server.flush()
            time.sleep(1.0 / STREAM_HZ)

    threading.Thread(target=stream, daemon=True).start()

    def command(word: str) -> str:
        if word == "tab":
            clients = server.get_clients
            return _wait(lambda: any(c.camera._state.image_width > 0 for c in clients().values()))
        if word == "stream":
            streaming.set()
            return "ok"
        if word == "still":
            streaming.clear()
            time.sleep(0.1)
            disc.position = (0.0, 0.0, 0.0015)
            return "ok"
        if word == "stop":
            server.stop()
            return "ok"
        return "?"

    return server, f"http://127.0.0.1:{server.get_port()}", command


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(kind: str) -> int:
    """Start the server, then answer one command per line of stdin."""
    server, url, command = serve_ours() if kind == "ours" else serve_bare()
    probe = server.scene.add_icosphere(PROBE, radius=0.002, color=(0, 0, 0), position=(0.2, 0.2, 0))
    _reply("url", url)
    for line in sys.stdin:
        word, *rest = line.split()
        if word == "probe":
            t = time.time()
            probe.position = (float(rest[0]), 0.2, 0.0)
            server.flush()
            _reply("t", repr(t))
            continue
        _reply(command(word))
        if word == "stop":
            break
    return 0


class Child:
    """A server process (`serve`, started in `repo`; `extra`: a bare page's
    `BARE_EXTRA`) and its command line."""

    def __init__(self, kind: str, repo: Path, extra: str | None = None) -> None:
        self.kind, self.repo = kind, repo
        env = dict(os.environ, BARE_EXTRA=extra) if extra else None
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), kind],
            cwd=repo,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        self.url = self._answer()[1]

    def _answer(self) -> list[str]:
        for line in self.proc.stdout:
            if line.startswith("@@ "):
                return line.split()[1:]
        raise RuntimeError(f"the {self.kind} server ({self.repo}) ended")

    def ask(self, *words) -> list[str]:
        self.proc.stdin.write(" ".join(map(str, words)) + "\n")
        self.proc.stdin.flush()
        return self._answer()

    def close(self) -> None:
        try:
            self.ask("stop")
            self.proc.stdin.close()
            self.proc.wait(10)
        except Exception:
            self.proc.kill()
            self.proc.wait(10)


if __name__ == "__main__":
    raise SystemExit(serve(sys.argv[1]))
