"""The workspace of one tab's page: viser scene nodes drawn from a session snapshot.

The workspace is the paper's screen, to scale in metres on the z = 0 plane,
camera straight down: centre and target circles, the red desired dot p_d,
the blue tool dot p. And what the participants could not see: the proxy p_s
and the virtual coupling (tool to proxy), the robot force f (orange, red
and labelled when |f| = F) and the human force h (green) as arrows, the
pointer (a black cross: the person's intention, the arm's equilibrium
point), the hand (a grey ring, the arm's endpoint) with the arm's line from
the pointer and the grip's line to the tool, a fading trail of the tool, the
five-bar's links. The offsets pointer -> hand -> tool are the force made
visible (pseudo-haptic feedback, Lecuyer et al. 2000): |h| / k_a and
|h| / k_g at rest. Optionally the proxy displacement e drawn magnified
(`e_gain`: the proxy marker at p + gain e), and the paths of the last
Compare H (app/realtime/compare.py), one colour per setting.

`Workspace` owns the nodes of one client's scene and only draws: the page
(app/web/page.py) registers the drag callbacks on `n_grab`, `n_floor` and
`n_pd_grab` and calls `draw_geometry` on a new world, `draw_state` on every
refresh, both inside `client.atomic()`.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from app.realtime.session import Snapshot
from app.realtime.world_view import WorldView
from scenes.sample import FIELDS

CAMERA_FOV = math.radians(30.0)  # vertical field of view, rad
MIN_ASPECT = 0.8  # narrowest canvas (width / height) the initial view must fit
GRAB_RADIUS = 0.012  # grab area around the tool dot, m (the 4 mm dot is too small for a mouse)
TARGET_GRAB_RADIUS = 0.025  # free play: the red ring outside the tool's grab area, m
FORCE_SCALE = 0.03  # arrow length per newton, m/N (the robot's 1 N: 3 cm)
ARROW_MAX = 0.08  # longest arrow drawn (the hand's force is capped there), m
ARROW_MIN = 0.004  # shorter arrows are not drawn (their head would dwarf them), m
TRAIL_SECONDS = 2.0  # fading trail length, s
TRAIL_STILL = 2e-4  # a trail spanning less than this is not drawn, m
LIVE_PATH_PERIOD = 0.2  # wall time between redraws of a Compare H path as it grows, s
BLUE, RED, ORANGE, GREEN = (30, 90, 255), (230, 30, 30), (255, 140, 0), (20, 160, 60)
GREY, PURPLE, DARK = (120, 120, 120), (150, 60, 200), (60, 60, 60)
BLACK = (0, 0, 0)
TRAIL_OLD = (215, 225, 255)  # the colour the trail fades to
POINTER_ARM = 0.002  # half-length of the pointer cross's bars, m
HAND_RADIUS = 0.0015  # the hand ring, m
# Heights above the floor plane, m: the tool, proxy, hand and pointer ride above the
# force arrows (their heads reach ~7 mm up), so a push along the arm never hides them.
Z_TOOL, Z_PROXY, Z_LINES, Z_HAND, Z_POINTER = 0.008, 0.0085, 0.0088, 0.009, 0.0092
# Compare H: one colour per setting (no guidance, too slow, appropriately slow, too fast).
COMPARE_COLORS = {
    "C0": (90, 90, 90),
    "C1": (0, 160, 210),
    "C2": (30, 170, 40),
    "C3": (210, 0, 170),
}


def workspace_frame(v: WorldView) -> tuple[tuple[float, float], float]:
    """Centre (m) and half-size (m) of the area to show for a world."""
    pts = [v.centre, *v.targets]
    if v.curve is not None:
        pts += [tuple(q) for q in np.asarray(v.curve)]
    xy = np.asarray(pts, float)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    mid = (lo + hi) / 2
    half_w, half_h = (hi - lo) / 2 + 0.02
    # Vertical half-size to show, for a canvas as narrow as MIN_ASPECT.
    extent = max(float(half_h), float(half_w) / MIN_ASPECT, 0.12)
    return (float(mid[0]), float(mid[1])), extent


def camera_height(extent: float) -> float:
    """Camera height (m) that shows +-extent vertically with CAMERA_FOV."""
    return extent / math.tan(CAMERA_FOV / 2)


def _ring(centre, radius: float, z: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.column_stack(
        (centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full(n + 1, z))
    )
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _grid_lines(half: float) -> tuple[np.ndarray, np.ndarray]:
    """x = const and y = const lines every 1 cm over [-half, half]; True every 5 cm."""
    n = round(half / 0.01)
    k = np.arange(-n, n + 1)
    c = k * 0.01
    vert = np.stack(
        (np.column_stack((c, -half + 0 * c, 0 * c)), np.column_stack((c, half + 0 * c, 0 * c))),
        axis=1,
    )
    horiz = vert[:, :, [1, 0, 2]]
    major = np.concatenate((k % 5 == 0, k % 5 == 0))
    return np.concatenate((vert, horiz)).astype(np.float32), major


def _grid(half: float) -> np.ndarray:
    return _grid_lines(half)[0]


def GRID_COLORS(half: float) -> np.ndarray:  # noqa: N802 (reads like the constant it is)
    major = _grid_lines(half)[1]
    c = np.where(major[:, None], 200, 235).astype(np.uint8)
    return np.repeat(np.repeat(c[:, None, :], 2, axis=1), 3, axis=2)


def _polyline(xy: np.ndarray, z: float) -> np.ndarray:
    pts = np.column_stack((xy, np.full(len(xy), z)))
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _arrow(start, vec, z: float) -> np.ndarray:
    n = math.hypot(*vec)
    k = FORCE_SCALE if n * FORCE_SCALE <= ARROW_MAX else ARROW_MAX / n
    return np.array(
        [[[start[0], start[1], z], [start[0] + k * vec[0], start[1] + k * vec[1], z]]],
        dtype=np.float32,
    )


class Workspace:
    """The scene nodes of one client (`n_*`), drawn from world views and snapshots."""

    def __init__(self, client: viser.ClientHandle) -> None:
        self.client = client
        self.still = False  # nothing moved at the last draw_state
        self._last_drawn: tuple | None = None
        self._camera_pending = None
        sc = client.scene
        sc.configure_environment_map(None)
        sc.set_up_direction("+z")

        def lines(name: str, points, color, width: float, **kw):
            """Line segments `width` px wide on screen."""
            return sc.add_line_segments(
                name, points, color, thickness=width, thickness_units="screen", **kw
            )

        def pad(name: str, radius: float, color, opacity: float, z: float, height=0.0002, **kw):
            """A flat see-through disc that takes drags (casts and takes no shadow)."""
            return sc.add_cylinder(
                name,
                radius=radius,
                height=height,
                color=color,
                opacity=opacity,
                position=(0, 0, z),
                cast_shadow=False,
                receive_shadow=False,
                **kw,
            )

        none = np.zeros((1, 2, 3), np.float32)
        # Scale: 1 cm grid lines, every 5th darker (plain lines: cheap in software WebGL).
        self.grid = lines("/ws/grid", _grid(0.3), GRID_COLORS(0.3), 1.0)
        self.n_centre = lines("/ws/centre", _ring((0, 0), 0.0025, 0.0), DARK, 1.5)
        self.n_targets = lines("/ws/targets", _ring((0, 0), 0.0025, 0.0), DARK, 1.5)
        self.n_curve = lines("/ws/curve", _ring((0, 0), 0.01, 0.0), RED, 1.5)
        self.n_trail = lines("/ws/trail", none, BLUE, 3.0)
        self.n_pd = sc.add_cylinder(
            "/ws/p_d", radius=0.0025, height=0.0005, color=RED, position=(0, 0, 0.001)
        )
        self.n_coupling = lines("/ws/coupling", none, PURPLE, 2.0)
        self.n_proxy = lines("/ws/p_s", _ring((0, 0), 0.0015, 0.0), PURPLE, 2.0)
        self.n_links = sc.add_line_segments("/ws/links", none, GREY, thickness=0.006, visible=False)
        self.n_tool = sc.add_cylinder(
            "/ws/tool", radius=0.002, height=0.0005, color=BLUE, position=(0, 0, Z_TOOL)
        )
        self.n_grab = pad("/ws/tool_grab", GRAB_RADIUS, BLUE, 0.12, 0.0015)
        self.n_hand = lines("/ws/hand", _ring((0, 0), HAND_RADIUS, 0.0, 24), DARK, 3.0)
        self.n_hand.visible = False
        self.n_grip = lines("/ws/grip", none, GREY, 1.0, visible=False)
        a = POINTER_ARM
        cross = np.array([[[-a, 0, 0], [a, 0, 0]], [[0, -a, 0], [0, a, 0]]], np.float32)
        self.n_pointer = lines("/ws/pointer", cross, BLACK, 3.0, visible=False)
        self.n_arm = lines("/ws/arm", none, DARK, 1.0, visible=False)
        self.n_e_gain = sc.add_label("/ws/e_gain", "", anchor="top-left", visible=False)
        self.n_compare = {
            name: lines(f"/ws/compare/{name}", none, color, 3.0, visible=False)
            for name, color in COMPARE_COLORS.items()
        }
        self.n_compare_label = sc.add_label(
            "/ws/compare/label", "", anchor="center-center", font_screen_scale=1.4, visible=False
        )
        self._compare_drawn: tuple | None = None
        self._live_drawn = -math.inf
        arrow = {"shaft_radius": 0.0012, "head_radius": 0.0035, "head_length": 0.007}
        self.n_f = sc.add_arrows("/ws/f", np.zeros((1, 2, 3)) + 1e-4, ORANGE, **arrow)
        self.n_h = sc.add_arrows("/ws/h", np.zeros((1, 2, 3)) + 1e-4, GREEN, **arrow)
        self.n_sat = sc.add_label(
            "/ws/saturated", "|f| = F (saturated)", anchor="bottom-center", visible=False
        )
        self.n_countdown = sc.add_label(
            "/ws/countdown",
            "",
            position=(0.0, 0.13, 0.01),
            font_screen_scale=2.0,
            anchor="center-center",
        )
        # Free play: a ring around the tool's grab area.
        self.n_pd_grab = pad("/ws/p_d_grab", TARGET_GRAB_RADIUS, RED, 0.08, 0.0008, visible=False)
        # Under everything: a transparent floor that takes left-drags on empty
        # space, so they do not orbit the camera off the top-down view (wheel
        # zooms, right-drag pans, "Reset View" returns). A press near the tool
        # grabs it, as on the tool.
        self.n_floor = pad("/ws/floor", 2.0, (255, 255, 255), 0.0, -0.003, height=0.0001)

    def redraw(self) -> None:
        """Draw the state at the next `draw_state` even if nothing moved."""
        self._last_drawn = None

    def show_countdown(self, text: str) -> None:
        self.n_countdown.text = text
        self.n_countdown.visible = bool(text)

    def draw_geometry(self, v: WorldView, first: bool) -> None:
        """Static parts: circles, curve, grid, camera. On every new world."""
        self._last_drawn = None
        z = 0.0
        self.n_centre.points = _ring(v.centre, max(v.target_diameter / 2, 0.002), z)
        self.n_centre.visible = v.task == "positioning"
        if v.task == "positioning" and v.targets:
            rings = [_ring(t, v.target_diameter / 2, z) for t in v.targets]
            rings += [_ring(t, v.tolerance, z, 24) for t in v.targets]
            self.n_targets.points = np.concatenate(rings)
            self.n_targets.visible = True
        else:
            self.n_targets.visible = False
        if v.curve is not None:
            self.n_curve.points = _polyline(np.asarray(v.curve), -0.0005)
            self.n_curve.visible = True
        else:
            self.n_curve.visible = False
        self.n_pd.radius = v.target_diameter / 2 * (0.999 if v.task != "positioning" else 0.9)
        self.n_tool.radius = v.tool_diameter / 2
        self.n_links.visible = bool(v.segments)
        (cx, cy), extent = workspace_frame(v)
        half = math.ceil(2 * extent / 0.05) * 0.05
        self.grid.points = _grid(half)
        self.grid.colors = GRID_COLORS(half)
        self.grid.position = (round(cx / 0.05) * 0.05, round(cy / 0.05) * 0.05, -0.002)
        self.n_countdown.position = (cx, cy + extent - 0.015, 0.01)
        self.n_compare_label.position = (cx, cy - extent + 0.012, 0.01)
        self._compare_drawn = None
        if first:  # the server's initial camera already shows the first world
            return
        self.set_camera((cx, cy), extent)

    def set_camera(self, centre, extent: float) -> None:
        self._camera_pending = (centre, extent)
        self.apply_camera()

    def apply_camera(self) -> None:
        """Look straight down on the workspace (once the client has sent its camera)."""
        if self._camera_pending is None:
            return
        (cx, cy), extent = self._camera_pending
        cam = self.client.camera
        if cam._state.update_timestamp == 0.0:
            return  # no camera state from the browser yet: try again next frame
        cam.fov = CAMERA_FOV
        cam.up_direction = (0.0, 1.0, 0.0)
        cam.position = (cx, cy, camera_height(extent))  # moves look_at along
        cam.look_at = (cx, cy, 0.0)
        self._camera_pending = None

    def draw_state(
        self, snap: Snapshot, v: WorldView, forces: bool, trail: bool, e_gain: float = 1.0
    ) -> None:
        """The moving parts; `forces`: show forces, proxy, pointer and hand; `trail`: the
        trail; `e_gain`: the proxy drawn at p + e_gain e (1: where it is).

        Sets `still` when nothing moved since the last call (nothing is sent then).
        """
        s = snap.sample
        if s is None:
            return
        hs = v.hand
        drawn = (*s[1:13], s.saturated, hs.gripping, hs.x, hs.y, hs.ux, hs.uy)
        drawn += (forces, trail, e_gain)
        last = self._last_drawn
        self.still = (
            last is not None
            and not self.n_trail.visible  # a fading trail still changes
            and max(abs(a - b) for a, b in zip(drawn, last, strict=True)) < 1e-7
        )
        if self.still:
            return  # nothing moved: no messages (an idle tab costs next to nothing)
        self._last_drawn = drawn
        self.n_tool.position = (s.px, s.py, Z_TOOL)
        self.n_grab.position = (s.px, s.py, 0.0015)
        self.n_pd.position = (s.pdx, s.pdy, 0.001)
        self.n_pd_grab.position = (s.pdx, s.pdy, 0.0008)
        self.n_pd_grab.visible = v.task == "free"
        qx, qy = s.px + e_gain * s.ex, s.py + e_gain * s.ey  # p_s when e_gain = 1
        self.n_proxy.position = (qx, qy, Z_PROXY)
        self.n_proxy.visible = forces and v.setting.controller != "none"
        self.n_coupling.points = np.array([[[s.px, s.py, Z_PROXY], [qx, qy, Z_PROXY]]], np.float32)
        self.n_coupling.visible = self.n_proxy.visible
        self.n_e_gain.visible = self.n_proxy.visible and e_gain != 1.0
        if self.n_e_gain.visible:
            self.n_e_gain.text = f"e x{e_gain:g}"
            self.n_e_gain.position = (qx + 0.002, qy - 0.002, Z_PROXY)
        fmag, hmag = math.hypot(s.fx, s.fy), math.hypot(s.hx, s.hy)
        self.n_f.visible = forces and fmag * FORCE_SCALE > ARROW_MIN
        if self.n_f.visible:
            self.n_f.points = _arrow(s.p, s.f, 0.003)
            self.n_f.colors = np.array([RED if s.saturated else ORANGE], np.uint8)
        self.n_h.visible = forces and hmag * FORCE_SCALE > ARROW_MIN
        if self.n_h.visible:
            self.n_h.points = _arrow(s.p, s.h, 0.0032)
        self.n_sat.visible = bool(s.saturated) and forces
        self.n_sat.position = (s.px, s.py + 0.01, 0.004)
        grip = bool(hs.gripping) and forces
        self.n_hand.visible = self.n_grip.visible = grip
        self.n_pointer.visible = self.n_arm.visible = grip
        if grip:
            self.n_hand.position = (hs.x, hs.y, Z_HAND)
            self.n_pointer.position = (hs.ux, hs.uy, Z_POINTER)
            z = Z_LINES
            self.n_grip.points = np.array([[[hs.x, hs.y, z], [s.px, s.py, z]]], np.float32)
            self.n_arm.points = np.array([[[hs.ux, hs.uy, z], [hs.x, hs.y, z]]], np.float32)
        if v.segments:
            seg = np.array([[[a[0], a[1], 0.0], [b[0], b[1], 0.0]] for a, b in v.segments])
            self.n_links.points = seg.astype(np.float32)
        self._draw_trail(snap, trail)

    def _draw_trail(self, snap: Snapshot, trail: bool) -> None:
        h = snap.history
        ix, iy = FIELDS.index("px"), FIELDS.index("py")
        keep = h[h[:, 0] >= h[-1, 0] - TRAIL_SECONDS] if len(h) else h
        moving = len(keep) >= 2 and (
            np.ptp(keep[:, ix]) > TRAIL_STILL or np.ptp(keep[:, iy]) > TRAIL_STILL
        )
        self.n_trail.visible = bool(trail and moving)
        if not self.n_trail.visible:
            return  # a tool at rest has no trail to draw (and costs no messages)
        pts = _polyline(keep[:, (ix, iy)], 0.0008).astype(np.float32)
        age = (keep[-1, 0] - keep[:, 0]) / TRAIL_SECONDS  # 0 newest .. 1 oldest
        a = np.clip(np.stack((age[:-1], age[1:]), axis=1), 0, 1)[..., None]
        colors = (np.array(BLUE) * (1 - a) + np.array(TRAIL_OLD) * a).astype(np.uint8)
        self.n_trail.points = pts
        self.n_trail.colors = colors

    def draw_compare(self, c, wall: float = 0.0) -> bool:
        """The paths of a comparison (`app.realtime.compare.CompareView`, or None: nothing); the
        running trial's path grows every LIVE_PATH_PERIOD s of `wall` time. True if
        anything was redrawn."""
        key = None
        if c is not None:
            key = (c.serial, c.status, c.current, len(c.rows))
        if key == self._compare_drawn and (
            c is None or c.current is None or wall - self._live_drawn < LIVE_PATH_PERIOD
        ):
            return False
        self._compare_drawn = key
        self._live_drawn = wall
        paths = {} if c is None else {r.setting: r.path for r in c.rows}
        if c is not None and c.current is not None:
            paths[c.current] = c.live
        for name, node in self.n_compare.items():
            xy = paths.get(name)
            node.visible = xy is not None and len(xy) >= 2
            if node.visible:
                node.points = _polyline(np.asarray(xy), 0.0009).astype(np.float32)
        self.n_compare_label.visible = c is not None and c.current is not None
        if self.n_compare_label.visible:
            i = c.settings.index(c.current)
            self.n_compare_label.text = (
                f"Compare H: {c.current}, {c.legend[i]} ({i + 1} of {len(c.settings)})"
            )
        return True
