"""The harness itself: a drag on a throwaway scene node reaches `on_drag`."""

from __future__ import annotations

import pytest

from tests.support.browser import drag, node_xy, wait_for, wait_ready

pytestmark = pytest.mark.browser


def test_drag_reaches_on_drag(browser):
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        server.scene.configure_environment_map(None)
        server.initial_camera.position = (0.0, 0.0, 0.5)
        server.initial_camera.look_at = (0.0, 0.0, 0.0)
        server.initial_camera.up = (0.0, 1.0, 0.0)
        node = server.scene.add_cylinder("/probe", radius=0.02, height=0.002, color=(0, 0, 255))
        events: list[tuple[str, tuple[float, float, float]]] = []

        @node.on_drag
        async def _(event) -> None:
            events.append((event.phase, event.end_position))

        page = browser.open(f"http://127.0.0.1:{server.get_port()}")
        wait_ready(
            page,
            ["/probe"],
            lambda: any(c.camera.image_width > 0 for c in server.get_clients().values()),
        )
        x, y = node_xy(page, "/probe")
        assert abs(x - 400) < 5 and abs(y - 300) < 5  # straight down at the origin
        drag(page, (x, y), (x + 100, y))
        wait_for(lambda: events and events[-1][0] == "end", 15, "the drag's end")
        phases = [p for p, _ in events]
        assert phases[0] == "start" and phases[-1] == "end" and "update" in phases
        end_x = events[-1][1][0]
        assert end_x > 0.05  # 100 px to the right at 0.5 m is ~0.13 m
    finally:
        server.stop()
