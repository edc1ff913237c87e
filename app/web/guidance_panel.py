"""The page's "Guidance" folder: the control law and its parameters.

The presets of the device's table (C0-C5, PD), the controller, K, B, H, F (or
F_tau), T as typed numbers with units and ranges (`LAW_FIELDS`), log sliders
for K and H, and a line with the setting in use. Callbacks only queue
`world.set_setting` on the session; `sync(setting)` copies the world's setting
back (once per change).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import viser

from app.web.numbers import NumberField, finite
from scenes.presets import get_setting

if TYPE_CHECKING:
    from app.web.page import Page

# What the controls accept: (unit, low, high, step). Values outside get a
# visible message and change nothing. Typed values are parsed by app/web/numbers.py.
LAW_FIELDS: dict[str, tuple[str, float, float, float]] = {
    "K": ("N/m", 1e-3, 1e6, 1.0),
    "B": ("N s/m", 0.0, 1e5, 0.1),
    "H": ("s", 0.0, 10.0, 0.001),
    "F": ("N", 0.0, 100.0, 0.01),
    "F_tau": ("N m", 0.0, 100.0, 0.01),
    "T": ("s", 1e-4, 1e-2, 1e-6),
}
# Log-scale sliders next to the number inputs: (log10 low, log10 high, step).
LOG_SLIDERS: dict[str, tuple[float, float, float]] = {
    "K": (-1.0, 6.0, 0.05),
    "H": (-3.0, 0.5, 0.05),
}
CONTROLLER_MENU = {
    "PSMC (eq. 11)": "psmc",
    "saturated PD (eq. 15)": "pd",
    "torque-limited PSMC (eq. 16)": "tl_psmc",
    "none": "none",
}
PRESETS = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")


class GuidancePanel:
    """The guidance controls of one page (built inside its open GUI folder)."""

    def __init__(self, page: Page) -> None:
        self.page = page
        gui = page.client.gui
        self.shown = None  # the Setting the controls show (None: show the next one)
        self.gui_presets = gui.add_button_group("Preset", PRESETS)
        self.gui_controller = gui.add_dropdown("Controller", tuple(CONTROLLER_MENU))
        self.gui_params: dict[str, NumberField] = {}
        for name, (unit, lo, hi, _step) in LAW_FIELDS.items():
            self.gui_params[name] = page.number_field(
                name, name, unit, lo, hi, lambda x, n=name: self.set_param(n, x)
            )
        self.gui_log: dict[str, viser.GuiSliderHandle] = {}
        for name, (lo, hi, step) in LOG_SLIDERS.items():
            unit = LAW_FIELDS[name][0]
            self.gui_log[name] = h = gui.add_slider(
                f"log10 {name}", lo, hi, step, lo, hint=f"{name} on a log scale ({unit})"
            )
            h.on_update(lambda e, n=name: self._on_log(e, n))
        self.gui_setting = gui.add_markdown("")
        self.gui_presets.on_click(lambda e: self._on_preset(e.target.value))
        self.gui_controller.on_update(self._on_controller)

    def forget(self) -> None:
        """The next `sync` shows the setting in use again (after an input was refused)."""
        self.shown = None

    def sync(self, s) -> bool:
        """Show the world's `Setting` if it changed; returns whether it did."""
        if s == self.shown:
            return False
        self.shown = s
        for name, h in self.gui_params.items():
            h.set_value(float(getattr(s, name)))
        for name, h in self.gui_log.items():
            x = float(getattr(s, name))
            lo, hi, _ = LOG_SLIDERS[name]
            h.value = min(max(math.log10(x), lo), hi) if x > 0 else lo
        label = {c: k for k, c in CONTROLLER_MENU.items()}[s.controller]
        self.gui_controller.value = label
        FK = s.F / s.K if s.K > 0 else math.inf
        self.gui_setting.content = (
            f"Setting **{s.name}**: {s.controller}, K {s.K:g} N/m, B {s.B:g} N s/m, "
            f"H {s.H:g} s, F {s.F:g} N, T {s.T * 1e3:.4g} ms; F/K = {FK * 1e3:.3g} mm"
        )
        self.gui_params["F_tau"].visible = s.controller == "tl_psmc"
        self.gui_params["F"].visible = s.controller != "tl_psmc"
        return True

    def _on_preset(self, name: str) -> None:
        if name not in PRESETS:
            return self.page._unexpected("preset", name, PRESETS)

        def apply(w) -> None:
            w.set_setting(get_setting(w.device.name, name, getattr(w, "experiment", None)))

        self.page._do(apply, f"preset {name}: ")
        self.page._clear_message()

    def _on_controller(self, event) -> None:
        if event.client is None:
            return
        c = CONTROLLER_MENU.get(self.gui_controller.value)
        if c is None:
            return self.page._unexpected("controller", self.gui_controller.value, CONTROLLER_MENU)
        self.page._do(lambda w: w.set_setting(w.setting.with_(controller=c)), "controller: ")
        self.page._clear_message()

    def _on_log(self, event, name: str) -> None:
        if event.client is None:
            return
        x = self.gui_log[name].value
        lo, hi, _ = LOG_SLIDERS[name]
        if not (finite(x) and lo <= x <= hi):
            return self.page._unexpected(f"log10 {name}", x, (f"[{lo:g}, {hi:g}]",))
        self.set_param(name, float(f"{10.0**x:.3g}"))

    def set_param(self, name: str, value: float) -> None:
        unit, lo, hi, _ = LAW_FIELDS[name]
        if not (finite(value) and lo <= value <= hi):
            self.page.show_error(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self.page._do(lambda w: w.set_setting(w.setting.with_(**{name: value})), f"{name}: ")
        self.page._clear_message()
