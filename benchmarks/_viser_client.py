"""A raw websocket client of the viser page (no browser): what a crafted client sends.

Used by the serve benchmarks and, through `tests.support.raw_client`, by the tests.
"""

from __future__ import annotations

import time

import msgspec
import viser
import websockets.sync.client as ws_client

CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (0.0, 0.0, 1.0),
    "fov": 1.0,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": (0.0, 0.0, 0.0),
    "up_direction": (0.0, 1.0, 0.0),
}


def connect(port: int, *, host: str = "127.0.0.1", origin: str | None = "same", path: str = "/",
            cookie: str | None = None, sock=None):  # fmt: skip
    """A websocket to the server as a browser tab would open it (Origin: the page's)."""
    if origin == "same":
        origin = f"http://{host}:{port}"
    headers = {"Cookie": cookie} if cookie else None
    return ws_client.connect(
        f"ws://{host}:{port}{path}",
        origin=origin,
        additional_headers=headers,
        subprotocols=[f"viser-v{viser.__version__}"],
        max_size=None,
        open_timeout=10,
        sock=sock,
    )


def send(ws, message: dict) -> None:
    ws.send(msgspec.msgpack.encode(message))


def become_a_tab(ws) -> None:
    """One camera message: viser counts the client as connected (a session starts)."""
    send(ws, CAMERA)


def gui_update(ws, uuid: str, value: object) -> None:
    """What a GUI control sends when the user changes it (any value a crafted client likes)."""
    send(ws, {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})


def drain(ws, seconds: float) -> None:
    """Read (and drop) what the server sends for a while, as a live tab would."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            ws.recv(timeout=max(0.0, end - time.monotonic()))
        except TimeoutError:
            return
