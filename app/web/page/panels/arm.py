"""The page's "Arm (the person)" folder: who holds the handle.

The preset (relaxed / normal / stiff / rigid with the device's grip; "custom"
after an edit), the feed-forward internal model, a line with the arm's natural
frequency, damping ratio and what 1 N does to it, and each parameter as a
typed number (`ARM_FIELDS`, the cited ranges of scenes/arm.py widened by
`PAGE_SPAN`). Callbacks only queue commands on the session
(`app.realtime.drivers.set_own_arm`); `show(arm)` shows the world's arm (the page
calls it once per change, app/web/page/echo.py).
"""

from __future__ import annotations

import math
from dataclasses import replace

from app.realtime.drivers import own_arm, set_own_arm
from app.web.draw.sending import Every
from app.web.page.context import PageContext
from app.web.page.inputs import on_input
from app.web.page.numbers import NumberField, finite
from scenes.arm import (
    ARM_PRESETS,
    ARM_RANGES,
    DEFAULT_FEEDFORWARD,
    EFFORT_LIMITS,
    PAGE_ARMS,
    arm_preset,
    preset_of,
)

NOW_PERIOD = 0.25  # wall time between updates of the arm's "Now" line, s
PAGE_SPAN = 10.0  # the page accepts the arm's cited ranges widened this much either way
_k, _m, _b = ARM_RANGES["stiffness"], ARM_RANGES["mass"], ARM_RANGES["damping"]
# The arm's fields: name -> (label, unit, low, high, step). Values outside get a
# visible message and change nothing.
ARM_FIELDS: dict[str, tuple[str, str, float, float, float]] = {
    "mass": ("mass", "kg", _m[0] / PAGE_SPAN, _m[1] * PAGE_SPAN, 0.01),
    "stiffness": ("stiffness", "N/m", _k[0] / PAGE_SPAN, _k[1] * PAGE_SPAN, 1.0),
    "damping": ("damping", "N s/m", 0.0, _b[1] * PAGE_SPAN, 0.1),
    "grip_stiffness": ("grip stiffness", "N/m", 0.0, 1e5, 1.0),
    "grip_damping": ("grip damping", "N s/m", 0.0, 1e4, 0.1),
    "force_cap": ("force cap", "N", 0.0, 500.0, 0.1),
    "smoothing": ("pointer smoothing", "s", 1e-3, 1.0, 0.001),
    **{name: (label, unit, lo, hi, 0.001) for name, (label, unit, lo, hi) in EFFORT_LIMITS.items()},
}
CUSTOM_ARM = "custom"  # shown in the preset selector when the arm is no preset


def arm_line(p) -> str:
    """The arm in words: its natural frequency and damping ratio, and what a 1 N push
    moves at rest (pointer -> hand 1 N / k_a, hand -> tool 1 N / k_g)."""
    grip = f"{1e3 / p.grip_stiffness:.2g} mm" if p.grip_stiffness > 0 else "inf"
    if p.rigid:
        return f"Arm: rigid (the hand is the pointer, k_a -> inf); 1 N moves the tool {grip}."
    wn = p.natural_frequency
    return (
        f"Arm at rest: natural frequency {wn / (2 * math.pi):.2g} Hz ({wn:.3g} rad/s), "
        f"damping ratio {p.damping_ratio:.2f}; at 1 N the hand gives "
        f"{1e3 / p.impedance(1.0)[0]:.2g} mm, the grip {grip}. It stiffens by "
        f"{p.effort_stiffness:g} N/m per N it pushes; it has learned "
        f"{100 * p.learned_friction:.0f} % of the handle's friction."
    )


def arm_now(p, hand) -> str:
    """The arm this moment (`ArmParams` p, `ArmState` hand): how hard it pushes and the
    stiffness and damping that effort gives it."""
    if p.rigid:
        return "Now: rigid."
    k, b = p.impedance(hand.effort)
    state = f"pushing {hand.effort:.1f} N" if hand.gripping else "not gripping"
    return f"**Now:** {state} · stiffness {k:.0f} N/m · damping {b:.1f} N s/m"


class ArmPanel:
    """The arm controls of one page (built inside its open GUI folder)."""

    def __init__(self, ctx: PageContext) -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.gui_preset = gui.add_dropdown(
            "Arm preset",
            ARM_PRESETS,
            initial_value=PAGE_ARMS["B"],  # the page starts on device B; `show` follows
            hint="co-contraction: relaxed, normal, stiff; rigid = the arm as a "
            "position source (only the grip gives). The device's grip is kept.",
        )
        self.gui_feedforward = gui.add_checkbox(
            "Feed-forward (internal model)",
            DEFAULT_FEEDFORWARD,
            hint="the arm adds the force its own mass needs to follow the pointer",
        )
        self.gui_line = gui.add_markdown("")
        self.gui_now = gui.add_markdown("")
        self._now_due = Every(NOW_PERIOD)
        with gui.add_folder("Arm parameters", expand_by_default=False):
            self.gui_fields: dict[str, NumberField] = {}
            for name, (label, unit, lo, hi, _step) in ARM_FIELDS.items():
                self.gui_fields[name] = ctx.number_field(
                    label, label, unit, lo, hi, lambda x, n=name: self.set_field(n, x)
                )
        on_input(self.gui_preset, self._on_arm_preset)
        on_input(self.gui_feedforward, self._on_feedforward)

    def set_field(self, name: str, value: float) -> None:
        label, unit, lo, hi, _ = ARM_FIELDS[name]
        if not (finite(value) and lo <= value <= hi):
            self.ctx.show_error(f"{label} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self.ctx.submit(
            lambda w: set_own_arm(w, replace(own_arm(w), **{name: value})), f"{label}: "
        )

    def _on_arm_preset(self, name: str) -> None:
        if name == CUSTOM_ARM:
            return

        def apply(w) -> None:
            ff = own_arm(w).feedforward
            set_own_arm(w, arm_preset(name, w.device.name, feedforward=ff))

        self.ctx.submit(apply, f"arm {name}: ")

    def _on_feedforward(self, value: bool) -> None:
        on = bool(value)
        self.ctx.submit(
            lambda w: set_own_arm(w, replace(own_arm(w), feedforward=on)), "feed-forward: "
        )

    def draw_now(self, v, wall: float) -> None:
        """The arm's effort, stiffness and damping now (WorldView v), at most every
        NOW_PERIOD of `wall` time (viser sends the text only if it changed)."""
        if self._now_due.due(wall):
            self.gui_now.content = arm_now(v.hand_params, v.hand)

    def show(self, arm) -> None:
        """Show the world's arm (`ArmParams`): preset, feed-forward, line, fields."""
        for name, h in self.gui_fields.items():
            h.set_value(float(getattr(arm, name)))
        preset = preset_of(arm) or CUSTOM_ARM
        options = ARM_PRESETS if preset != CUSTOM_ARM else (*ARM_PRESETS, CUSTOM_ARM)
        if tuple(self.gui_preset.options) != options:
            self.gui_preset.options = options
        self.gui_preset.value = preset
        self.gui_feedforward.value = bool(arm.feedforward)
        self.gui_line.content = arm_line(arm)
