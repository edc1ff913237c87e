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

The shapes are made in app/web/draw/shapes.py, the Compare H paths drawn by
app/web/draw/compare_overlay.py. `Workspace` owns the nodes of one client's scene
and only draws: the page (app/web/page/page.py) registers the drag callbacks on
`n_grab`, `n_floor` and `n_pd_grab` and calls `draw_geometry` on a new world,
`draw_state` about 30 times a second, both inside `client.atomic()`, and
`apply_camera` on every refresh: the camera shows the whole workspace on the
canvas's own shape (an upright phone or tablet too), and is aimed again when
that shape changes or the browser puts its camera back.

Light for the browser (it redraws every node each frame): nodes are made once,
then updated, only by more than `SEND_TOL` (app/web/draw/sending.py), never while
hidden; alike nodes are one; no shadows (none to see from above); a wireframe
floor; curves with no more segments than the eye can tell (app/web/draw/shapes.py).
"""

from __future__ import annotations

import math

import numpy as np
import viser

from app.realtime.snapshot import Snapshot
from app.realtime.world_view import WorldView
from app.web.draw.compare_overlay import COMPARE_COLORS, CompareOverlay
from app.web.draw.sending import FRAME_SLACK, Every, Sent
from app.web.draw.shapes import (
    ARROW_MAX,
    ARROW_WIDTH,
    CAMERA_FOV,
    FORCE_SCALE,
    GRID_STEP,
    MIN_ASPECT,
    NONE,
    add_lines,
    add_pad,
    arrow,
    camera_height,
    canvas_aspect,
    effort_width,
    floor_triangle,
    grid,
    look_down,
    polyline,
    ring,
    simplify,
    vertex_colors,
    workspace_frame,
)
from app.web.draw.trail import FadingTrail
from scenes.sample import FIELDS

# Workspace, and the shapes' names the page's startup and the tests read from here.
__all__ = ["ARROW_MAX", "CAMERA_FOV", "COMPARE_COLORS", "FORCE_SCALE", "MIN_ASPECT",
           "Workspace", "camera_height", "canvas_aspect", "workspace_frame"]  # fmt: skip

GRAB_RADIUS = 0.012  # grab area around the tool dot, m (the 4 mm dot is too small for a mouse)
GRAB_PAD = "/ws/tool/grab"  # the drag pad: a child of the tool, so it moves with it
TARGET_GRAB_RADIUS = 0.025  # free play: the red ring outside the tool's grab area, m
ARROW_MIN = 0.004  # shorter arrows are not drawn (their head would dwarf them), m
REFRAME_TOL = 0.05  # the canvas's shape asks for a view this much wider or narrower: re-aim
TRAIL_SECONDS = 2.0  # fading trail length, s
TRAIL_PERIOD = 1 / 15  # wall time between trail redraws, s (its head lags the tool by less)
TRAIL_STILL = 2e-4  # a trail spanning less than this is not drawn, m
BLUE, RED, ORANGE, GREEN = (30, 90, 255), (230, 30, 30), (255, 140, 0), (20, 160, 60)
GREY, PURPLE, DARK, BLACK = (120, 120, 120), (150, 60, 200), (60, 60, 60), (0, 0, 0)
GRID_GREY = (200, 200, 200)
# An arrow's per-point colours as viser needs them (its three segments' two ends each).
ARROW_COLORS = {c: vertex_colors(np.broadcast_to(c, (3, 2, 3))) for c in (RED, ORANGE, GREEN)}
TRAIL_OLD = (215, 225, 255)  # the colour the trail fades to
POINTER_ARM = 0.002  # half-length of the pointer cross's bars, m
HAND_RADIUS = 0.0015  # the hand ring, m
# Heights above the floor plane, m: the tool, proxy, hand and pointer ride above the
# force arrows, so a push along the arm never hides them.
Z_TOOL, Z_PROXY, Z_LINES, Z_HAND, Z_POINTER = 0.008, 0.0085, 0.0088, 0.009, 0.0092


class Workspace:
    """The scene nodes of one client (`n_*`), drawn from world views and snapshots."""

    def __init__(self, client: viser.ClientHandle) -> None:
        self.client = client
        self.still = False  # nothing moved at the last draw_state
        self.sent = Sent()  # what the moving parts were last sent
        self._last_drawn: tuple | None = None
        self._trail_due = Every(TRAIL_PERIOD, FRAME_SLACK)  # every other refresh
        self.trail = FadingTrail(TRAIL_SECONDS, TRAIL_STILL, BLUE, TRAIL_OLD, 0.0008)
        self._framed: WorldView | None = None  # the world the camera frames
        self._shown_extent: float | None = None  # its vertical half-size shown, m (None: none)
        self._initial: tuple[float, float, float] | None = None  # the initial camera's place, m
        self._fit: tuple | None = None  # (aspect, centre, extent) of the framed world
        sc = client.scene
        sc.configure_environment_map(None)
        sc.configure_default_lights(True, cast_shadow=False)
        sc.set_up_direction("+z")
        self._add_geometry(sc)
        self._add_moving_parts(sc)
        self.compare = CompareOverlay(sc)  # the paths of the last Compare H
        self._add_forces_and_labels(sc)

    def _add_geometry(self, sc: viser.SceneApi) -> None:
        """The static parts: the grid, the centre, targets and curve."""
        # Scale: light grey lines every 5 cm (few: a long line is what software WebGL
        # pays for most, app/web/draw/shapes.py).
        self.grid = add_lines(sc, "/ws/grid", grid(0.3), GRID_GREY, 1.0)
        # The centre, the targets and their tolerance rings: one node (one draw).
        self.n_targets = add_lines(sc, "/ws/targets", ring((0, 0), 0.0025, 0.0), DARK, 1.5)
        self.n_curve = add_lines(sc, "/ws/curve", ring((0, 0), 0.01, 0.0), RED, 1.5)

    def _add_moving_parts(self, sc: viser.SceneApi) -> None:
        """The trail, p_d, the proxy, the links, the tool, the hand, pointer and arm."""
        trail_colors = vertex_colors(np.broadcast_to(BLUE, NONE.shape))  # per point: it fades
        self.n_trail = add_lines(sc, "/ws/trail", NONE, trail_colors, 3.0)
        self.n_pd = sc.add_cylinder(
            "/ws/p_d", radius=0.0025, height=0.0005, color=RED, position=(0, 0, 0.001)
        )
        self.n_coupling = add_lines(sc, "/ws/coupling", NONE, PURPLE, 2.0)
        self.n_proxy = add_lines(sc, "/ws/p_s", ring((0, 0), 0.0015, 0.0), PURPLE, 2.0)
        self.n_links = sc.add_line_segments("/ws/links", NONE, GREY, thickness=0.006, visible=False)
        self.n_tool = sc.add_cylinder(
            "/ws/tool", radius=0.002, height=0.0005, color=BLUE, position=(0, 0, Z_TOOL)
        )
        # The tool's drag pad moves with it (a child node: no message of its own).
        self.n_grab = add_pad(sc, GRAB_PAD, GRAB_RADIUS, BLUE, 0.12, 0.0015 - Z_TOOL)
        self.n_hand = add_lines(sc, "/ws/hand", ring((0, 0), HAND_RADIUS, 0.0), DARK, 3.0)
        self.n_hand.visible = False
        a = POINTER_ARM
        cross = np.array([[[-a, 0, 0], [a, 0, 0]], [[0, -a, 0], [0, a, 0]]], np.float32)
        self.n_pointer = add_lines(sc, "/ws/pointer", cross, BLACK, 3.0, visible=False)
        # The arm's line (pointer -> hand) and the grip's (hand -> tool): one node.
        arm_colors = np.array([[DARK, DARK], [GREY, GREY]], np.uint8)
        self.n_arm = add_lines(sc, "/ws/arm", np.zeros((2, 2, 3), np.float32),
                               vertex_colors(arm_colors), 1.0,
                               visible=False)  # fmt: skip
        self.n_e_gain = sc.add_label("/ws/e_gain", "", anchor="top-left", visible=False)

    def _add_forces_and_labels(self, sc: viser.SceneApi) -> None:
        """The force arrows, the saturation and countdown labels, the drag pads."""
        # f and h: one node of up to two arrows (one draw and one message, not two).
        force_colors = vertex_colors(np.broadcast_to(ORANGE, NONE.shape))  # per point
        self.n_forces = add_lines(sc, "/ws/forces", NONE, force_colors, ARROW_WIDTH)
        # Above the tool, moving with it (a child node: no message of its own).
        self.n_sat = sc.add_label("/ws/tool/saturated", "|f| = F (saturated)",
                                  position=(0.0, 0.01, 0.004 - Z_TOOL), anchor="bottom-center",
                                  visible=False)  # fmt: skip
        self.n_countdown = sc.add_label("/ws/countdown", "", position=(0.0, 0.13, 0.01),
                                        font_screen_scale=2.0, anchor="center-center")  # fmt: skip
        # Free play: a ring around the tool's grab area.
        self.n_pd_grab = add_pad(sc, "/ws/p_d_grab", TARGET_GRAB_RADIUS, RED, 0.08, 0.0008,
                                 visible=False)  # fmt: skip
        # Under everything: a transparent floor that takes left-drags on empty
        # space, so they do not orbit the camera off the top-down view (wheel
        # zooms, right-drag pans, "Reset View" returns). A press near the tool
        # grabs it, as on the tool. A wireframe takes the same drags (the
        # browser hit-tests its faces) and costs only the lines it draws: one
        # triangle (circumradius 4 m) has its three far outside the view. (A
        # 3-sided cylinder's caps drew six spokes through the middle of it:
        # about 5 ms of a software-WebGL frame, docs/benchmarks.md.)
        self.n_floor = sc.add_mesh_simple(
            "/ws/floor", *floor_triangle(4.0), color=(255, 255, 255), wireframe=True,
            opacity=0.0, cast_shadow=False, receive_shadow=False, position=(0, 0, -0.003),
        )  # fmt: skip

    def redraw(self) -> None:
        """Draw the state at the next `draw_state` even if nothing moved."""
        self._last_drawn = None
        self._trail_due.reset()
        self.sent.forget()

    def show_countdown(self, text: str) -> None:
        self.sent.exact(self.n_countdown, "text", text)
        self.sent.exact(self.n_countdown, "visible", bool(text))

    def draw_geometry(self, v: WorldView, first: bool) -> None:
        """Static parts: circles, curve, grid, camera. On every new world."""
        z = 0.0
        self.redraw()
        self.trail.reset()  # its history starts afresh
        rings = []
        if v.task == "positioning":
            rings = [ring(v.centre, max(v.target_diameter / 2, 0.002), z)]
            rings += [ring(t, v.target_diameter / 2, z) for t in v.targets]
            rings += [ring(t, v.tolerance, z) for t in v.targets]
            self.n_targets.points = np.concatenate(rings)
        self.n_targets.visible = bool(rings)
        if v.curve is not None:
            curve = np.asarray(v.curve)
            self.n_curve.points = polyline(curve[simplify(curve)], -0.0005)
            self.n_curve.visible = True
        else:
            self.n_curve.visible = False
        self.n_pd.radius = v.target_diameter / 2 * (0.999 if v.task != "positioning" else 0.9)
        self.n_tool.radius = v.tool_diameter / 2
        self.n_links.visible = bool(v.segments)
        (cx, cy), extent = workspace_frame(v)
        half = math.ceil(2 * extent / GRID_STEP) * GRID_STEP
        lines = grid(half)
        self.grid.points = lines
        step = GRID_STEP
        self.grid.position = (round(cx / step) * step, round(cy / step) * step, -0.002)
        self.n_countdown.position = (cx, cy + extent - 0.015, 0.01)
        self.compare.place(cx, cy, extent)
        self._framed, self._fit = v, None
        if first:  # the server's initial camera shows the first world (on a wide canvas)
            self._initial = (cx, cy, camera_height(extent))
        self._shown_extent = extent if first else None
        self.apply_camera()

    def apply_camera(self) -> None:
        """Look straight down on the workspace, all of it on the canvas's shape: for a new
        world; when the canvas changes shape (a narrow screen, the panel minimized or
        opened, a phone turned) so much that the view would not fit it (or would be far
        too small); and when the browser put its camera back to the initial one (Reset
        View, or a phone's page laid out anew) on a canvas that one does not fit. The
        user's own zoom and pan are left alone. Nothing before the client has sent its
        camera."""
        cam = self.client.camera
        aspect = canvas_aspect(cam)
        if aspect is None or self._framed is None:
            return
        if self._fit is None or self._fit[0] != aspect:  # once per shape (a refresh is hot)
            self._fit = (aspect, *workspace_frame(self._framed, aspect))
        _, centre, extent = self._fit
        initial = self._initial
        if initial is not None and math.dist(cam.position, initial) < 1e-6:  # put back there
            self._shown_extent = initial[2] * math.tan(CAMERA_FOV / 2)
        shown = self._shown_extent
        if shown is not None and abs(extent / shown - 1.0) <= REFRAME_TOL:
            return  # the view still fits: leave it (and the user's zoom) alone
        if look_down(cam, centre, extent):
            self._shown_extent = extent

    def draw_state(self, snap: Snapshot, v: WorldView, forces: bool, trail: bool,
                   e_gain: float = 1.0, wall: float | None = None) -> None:  # fmt: skip
        """The moving parts; `forces`: show forces, proxy, pointer and hand; `trail`: the
        trail; `e_gain`: the proxy drawn at p + e_gain e (1: where it is); `wall`: the wall
        time now, s (the trail is redrawn at most every TRAIL_PERIOD of it; None: now).

        Sets `still` when nothing moved since the last call (nothing is sent then);
        otherwise sends only the nodes that moved by more than `SEND_TOL`.
        """
        s = snap.sample
        if s is None:
            return
        hs = v.hand
        drawn = (*s[1:13], s.saturated, hs.gripping, hs.x, hs.y, hs.ux, hs.uy, hs.effort)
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
        self._draw_tool(s, v, forces, e_gain)
        self._draw_forces(s, forces)
        self._draw_hand(s, hs, v.hand_params.force_cap, forces)
        if v.segments:
            seg = np.array([[[a[0], a[1], 0.0], [b[0], b[1], 0.0]] for a, b in v.segments])
            self.sent.set(self.n_links, "points", seg.astype(np.float32))
        if wall is None or not (trail and self.n_trail.visible) or self._trail_due.due(wall):
            self._draw_trail(snap, trail)

    def _draw_tool(self, s, v: WorldView, forces: bool, e_gain: float) -> None:
        """The tool, the desired position, the proxy and the coupling."""
        put, show = self.sent.set, self.sent.exact
        put(self.n_tool, "position", (s.px, s.py, Z_TOOL))
        put(self.n_pd, "position", (s.pdx, s.pdy, 0.001))
        free = v.task == "free"
        show(self.n_pd_grab, "visible", free)
        if free:
            put(self.n_pd_grab, "position", (s.pdx, s.pdy, 0.0008))
        qx, qy = s.px + e_gain * s.ex, s.py + e_gain * s.ey  # p_s when e_gain = 1
        shown = forces and v.setting.law.guides
        show(self.n_proxy, "visible", shown)
        show(self.n_coupling, "visible", shown)
        gain = shown and e_gain != 1.0
        show(self.n_e_gain, "visible", gain)
        if shown:
            put(self.n_proxy, "position", (qx, qy, Z_PROXY))
            line = np.array([[[s.px, s.py, Z_PROXY], [qx, qy, Z_PROXY]]], np.float32)
            put(self.n_coupling, "points", line)
        if gain:
            show(self.n_e_gain, "text", f"e x{e_gain:g}")
            put(self.n_e_gain, "position", (qx + 0.002, qy - 0.002, Z_PROXY))

    def _draw_forces(self, s, forces: bool) -> None:
        """The arrows of f (orange, red when saturated) and h (green), the saturation label."""
        arrows, colors = [], []
        if forces and math.hypot(s.fx, s.fy) * FORCE_SCALE > ARROW_MIN:
            arrows.append(arrow(s.p, s.f, 0.003))
            colors.append(ARROW_COLORS[RED if s.saturated else ORANGE])
        if forces and math.hypot(s.hx, s.hy) * FORCE_SCALE > ARROW_MIN:
            arrows.append(arrow(s.p, s.h, 0.0032))
            colors.append(ARROW_COLORS[GREEN])
        self.sent.exact(self.n_forces, "visible", bool(arrows))
        if arrows:
            self.sent.set(self.n_forces, "points", np.concatenate(arrows))
            self.sent.set(self.n_forces, "colors", np.concatenate(colors), tol=0.0)
        self.sent.exact(self.n_sat, "visible", bool(s.saturated) and forces)

    def _draw_hand(self, s, hs, cap: float, forces: bool) -> None:
        """The hand, the pointer, the arm's and the grip's lines (while gripping), as wide
        as the arm's effort is against the grip's cap N."""
        grip = bool(hs.gripping) and forces
        for node in (self.n_hand, self.n_pointer, self.n_arm):
            self.sent.exact(node, "visible", grip)
        if grip:
            put, z = self.sent.set, Z_LINES
            put(self.n_hand, "position", (hs.x, hs.y, Z_HAND))
            put(self.n_pointer, "position", (hs.ux, hs.uy, Z_POINTER))
            pointer, hand, tool = (hs.ux, hs.uy, z), (hs.x, hs.y, z), (s.px, s.py, z)
            put(self.n_arm, "points", np.array([[pointer, hand], [hand, tool]], np.float32))
            self.sent.exact(self.n_arm, "thickness", effort_width(hs.effort, cap))

    def wants_history(self, wall: float) -> bool:
        """Whether a `draw_state` at `wall` may redraw the trail (it needs the history);
        not while nothing moves (as of the last draw)."""
        return not self.still and (not self.n_trail.visible or self._trail_due.ready(wall))

    def _draw_trail(self, snap: Snapshot, trail: bool) -> None:
        """The tool's last TRAIL_SECONDS, fading (nothing while it rests; as it was
        without the history)."""
        h = snap.history
        if h is None:
            return
        xy = h[:, [FIELDS.index("px"), FIELDS.index("py")]]
        drawn = trail and self.trail.draw(h[:, 0], xy)
        self.sent.exact(self.n_trail, "visible", bool(drawn))
        if drawn:
            self.sent.set(self.n_trail, "points", drawn[0])
            self.sent.set(self.n_trail, "colors", vertex_colors(drawn[1]), tol=0.0)

    def draw_compare(self, c, wall: float = 0.0) -> bool:
        """The paths of a comparison (app/web/draw/compare_overlay.py); True if redrawn."""
        return self.compare.draw(c, wall)
