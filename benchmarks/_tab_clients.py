"""Lightweight tabs for the benchmarks: websocket clients speaking viser's protocol.

A tab here does what a browser tab does to the server, without a browser:
it asks the URL `serve` prints for its page (following the front
server's redirect to a worker, if any), opens the page's websocket, sends
one camera message (viser then counts it as connected: a session starts),
reads every message the server sends, and drags the tool: a drag start on
the tool's pad, then drag updates at `DRAG_HZ` along a Lissajous, as a
hand moving the mouse would. It notes when each of the tool's position
updates (`SetPositionMessage` of `TOOL`) arrived: the refreshes a student
sees (`refreshes`). All tabs run on one asyncio loop in one
process (`run_tabs`), so the client side costs little of the machine.
"""

from __future__ import annotations

import asyncio
import http.client
import math
import time
import urllib.parse
from dataclasses import dataclass, field

import msgspec
import viser
import zstandard
from websockets.asyncio.client import connect

from benchmarks._viser_client import CAMERA

DRAG_HZ = 20.0  # drag updates per second, per tab
TOOL_PAD = "/ws/tool/grab"  # the tool's draggable pad (app/web/draw/workspace.py)
TOOL = "/ws/tool"  # the tool's node: its position updates are the refreshes a student sees


def page_of(url: str) -> str:
    """The page a tab opening `url` lands on (one redirect followed, if any)."""
    parts = urllib.parse.urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    try:
        conn.request("GET", (parts.path or "/") + (f"?{parts.query}" if parts.query else ""))
        resp = conn.getresponse()
        resp.read()
        location = resp.getheader("Location") if 300 <= resp.status < 400 else None
    finally:
        conn.close()
    return urllib.parse.urljoin(url, location) if location else url


def frame_messages(frame: bytes) -> list[dict]:
    """The messages in one websocket frame of viser's (zstd-compressed msgpack header)."""
    size = int.from_bytes(frame[:8], "little")
    n = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + n], max_output_size=size)
    return msgspec.msgpack.decode(inner)["messages"]


def drag_owner(messages: list[dict]) -> str | None:
    """The owner viser stamped on the tool pad's drag bindings (the tab's client id):
    a drag message must echo it to reach the tab's own scene."""
    for m in messages:
        if m.get("type") == "SetSceneNodeDragBindingsMessage" and m.get("name") == TOOL_PAD:
            return m.get("owner", "")
    return None


def drag_message(phase: str, x: float, y: float, owner: str = "") -> bytes:
    """What the page sends while the tool's pad is dragged (viser's SceneNodeDragMessage)."""
    return msgspec.msgpack.encode(
        {
            "type": "SceneNodeDragMessage",
            "phase": phase,
            "name": TOOL_PAD,
            "instance_index": None,
            "start_position": (x, y, 0.0),
            "start_screen_pos": (640.0, 400.0),
            "end_position": (x, y, 0.0),
            "end_screen_pos": (640.0, 400.0),
            "button": "left",
            "modifier": None,
            "owner": owner,
        }
    )


@dataclass
class TabCounts:
    """What one tab saw: its page, frames, messages and bytes received, drag updates sent."""

    page: str = ""
    frames: int = 0
    messages: int = 0
    bytes: int = 0
    drags: int = 0
    error: str | None = None
    stage: str = "redirect"  # how far it got: redirect, connect, page (built), drag or watch
    first_message: float | None = None  # monotonic time
    gaps: list[float] = field(default_factory=list)  # receive gaps > 0.25 s while dragging
    tool_times: list[float] = field(default_factory=list)  # monotonic times of tool updates
    owner: asyncio.Future | None = None  # resolves to the drag owner


def refreshes(tabs: list[TabCounts], a: float, b: float) -> list[float]:
    """Each tab's tool position updates a second between monotonic times a and b."""
    return [sum(a <= t < b for t in tab.tool_times) / (b - a) for tab in tabs]


async def _receive(ws, counts: TabCounts) -> None:
    last = None
    async for frame in ws:
        now = time.monotonic()
        counts.frames += 1
        counts.bytes += len(frame)
        messages = frame_messages(frame)
        counts.messages += len(messages)
        if any(m.get("type") == "SetPositionMessage" and m.get("name") == TOOL for m in messages):
            counts.tool_times.append(now)
        if not counts.owner.done():
            owner = drag_owner(messages)
            if owner is not None:
                counts.owner.set_result(owner)
        if counts.first_message is None:
            counts.first_message = now
        if last is not None and now - last > 0.25 and counts.drags:
            counts.gaps.append(now - last)
        last = now


async def _tab(i: int, url: str, start_drag: float, end: float, counts: TabCounts,
               drag: bool = True) -> None:  # fmt: skip
    page = await asyncio.to_thread(page_of, url)
    counts.page, counts.stage = page, "connect"
    parts = urllib.parse.urlsplit(page)
    origin = f"{parts.scheme}://{parts.netloc}"
    ws_url = urllib.parse.urlunsplit(("ws", parts.netloc, parts.path or "/", parts.query, ""))
    async with connect(
        ws_url,
        origin=origin,
        subprotocols=[f"viser-v{viser.__version__}"],
        max_size=None,
        open_timeout=30,
    ) as ws:
        counts.stage = "page"
        await ws.send(msgspec.msgpack.encode(CAMERA))
        counts.owner = asyncio.get_running_loop().create_future()
        reader = asyncio.create_task(_receive(ws, counts))
        owner = await asyncio.wait_for(counts.owner, 90)  # the page is built
        if not drag:  # a tab nobody touches: it only receives
            counts.stage = "watch"
            await asyncio.sleep(max(0.0, end - time.monotonic()))
            reader.cancel()
            return
        await asyncio.sleep(max(0.0, start_drag - time.monotonic()))
        counts.stage = "drag"
        await ws.send(drag_message("start", 0.0, 0.0, owner))
        k, period, x, y = 0, 1.0 / DRAG_HZ, 0.0, 0.0
        t0 = time.monotonic()
        while time.monotonic() < end:
            k += 1
            a = 0.7 * k * period + i
            x, y = 0.04 * math.sin(a), 0.03 * math.sin(2 * a)
            await ws.send(drag_message("update", x, y, owner))
            counts.drags += 1
            await asyncio.sleep(max(0.0, t0 + k * period - time.monotonic()))
        await ws.send(drag_message("end", x, y, owner))
        reader.cancel()


async def _run(url: str, n: int, drag_after: float, seconds: float, stagger: float,
               drag: bool) -> list[TabCounts]:  # fmt: skip
    counts = [TabCounts() for _ in range(n)]
    t0 = time.monotonic()
    end = t0 + n * stagger + drag_after + seconds
    tasks = []
    for i in range(n):
        tasks.append(asyncio.create_task(_tab(i, url, t0 + n * stagger + drag_after, end,
                                              counts[i], drag)))  # fmt: skip
        await asyncio.sleep(stagger)  # tabs open one after another, as students do
    for task, c in zip(tasks, counts, strict=True):
        try:
            await task
        except Exception as exc:
            c.error = f"{type(exc).__name__} at {c.stage}: {exc}"
    return counts


def run_tabs(url: str, n: int, *, drag_after: float = 2.0, seconds: float = 10.0,
             stagger: float = 0.05, drag: bool = True) -> list[TabCounts]:  # fmt: skip
    """Open n tabs on `url`, drag in all of them for `seconds` (after all are open
    and `drag_after` s more; `drag` False: nobody drags, the tabs only receive), then
    close them. Returns what each saw."""
    return asyncio.run(_run(url, n, drag_after, seconds, stagger, drag))
