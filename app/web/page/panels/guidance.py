"""The page's "Guidance" folder: the control law and its parameters.

The presets of the device's table (C0-C5, PD), the controller menu and one
typed number per law parameter, both built from the table of laws
(`controllers.laws.LAWS`) when the page is built, so a plug-in law loaded
before the server starts (`serve --law SPEC`) is in every tab's menu with its
parameters. A parameter name is one field whatever law declares it; the panel
shows the fields of the law in use only, with that law's unit and range. Log
sliders for K and H, and a line with the setting in use. Callbacks only queue
`world.set_setting` on the session; `show(setting)` shows the world's setting
(the page calls it once per change, app/web/page/echo.py).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import viser

from app.web.page.context import PageContext
from app.web.page.inputs import on_input
from app.web.page.numbers import NumberField, finite
from controllers.laws import LAWS, STANDARD_PARAMS, Law, law_fields
from scenes.presets import get_setting

# Log-scale sliders next to the number inputs: (log10 low, log10 high, step).
LOG_SLIDERS: dict[str, tuple[float, float, float]] = {
    "K": (-1.0, 6.0, 0.05),
    "H": (-3.0, 0.5, 0.05),
}
PRESETS = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")


def controller_menu(laws: Iterable[Law] | None = None) -> dict[str, str]:
    """The controller dropdown: label -> law name, in table order (a label two laws
    share gets the name added, so every entry is one law)."""
    laws = list(LAWS.values() if laws is None else laws)
    labels = [law.label for law in laws]
    return {
        (law.label if labels.count(law.label) == 1 else f"{law.label} [{law.name}]"): law.name
        for law in laws
    }


def parameter_fields(laws: Iterable[Law] | None = None) -> dict[str, tuple[str, float, float]]:
    """name -> (unit, low, high) of every parameter of the laws, one entry per name
    (the unit of the first law declaring it; the range spans all of them): the
    setting's own K B H F F_tau T first, then the plug-ins' extras as met."""
    out: dict[str, tuple[str, float, float]] = {}
    for law in LAWS.values() if laws is None else laws:
        for name, unit, lo, hi in law_fields(law):
            if name in out:
                u, lo0, hi0 = out[name]
                out[name] = (u, min(lo, lo0), max(hi, hi0))
            else:
                out[name] = (unit, lo, hi)
    first = [n for n in STANDARD_PARAMS if n in out]
    return {n: out[n] for n in first + [n for n in out if n not in first]}


def law_ranges(law: Law) -> dict[str, tuple[str, float, float]]:
    """name -> (unit, low, high) of `law`'s parameters."""
    return {name: (unit, lo, hi) for name, unit, lo, hi in law_fields(law)}


def param_value(setting, name: str) -> float:
    """The value of parameter `name` in a setting (one of its fields or an extra)."""
    extra = dict(setting.extra)
    return float(extra[name] if name in extra else getattr(setting, name))


def setting_line(s) -> str:
    """The markdown line of the setting in use: its law and that law's parameters."""
    law = s.law
    ranges = law_ranges(law)
    parts = []
    for name, (unit, _, _) in ranges.items():
        x = param_value(s, name)
        parts.append(f"T {x * 1e3:.4g} ms" if name == "T" else f"{name} {x:g} {unit}")
    line = f"Setting **{s.name}**: {law.label}" + (", " + ", ".join(parts) if parts else "")
    FK = law.coupling_bound(s)
    if FK is not None:
        line += f"; F/K = {FK * 1e3:.3g} mm"
    return line


class GuidancePanel:
    """The guidance controls of one page (built inside its open GUI folder)."""

    def __init__(self, ctx: PageContext) -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.shown = None  # the Setting the controls show (None: none yet)
        self.menu = controller_menu()  # label -> law name, as the table is now
        self.fields = parameter_fields()  # name -> (unit, low, high) over all laws
        self.gui_presets = gui.add_button_group("Preset", PRESETS)
        self.gui_controller = gui.add_dropdown("Controller", tuple(self.menu))
        self.gui_params: dict[str, NumberField] = {}
        for name, (unit, lo, hi) in self.fields.items():
            self.gui_params[name] = ctx.number_field(
                name, name, unit, lo, hi, lambda x, n=name: self.set_param(n, x)
            )
        self.gui_log: dict[str, viser.GuiSliderHandle] = {}
        for name, (lo, hi, step) in LOG_SLIDERS.items():
            unit = self.fields.get(name, ("",))[0]
            self.gui_log[name] = h = gui.add_slider(
                f"log10 {name}", lo, hi, step, lo, hint=f"{name} on a log scale ({unit})"
            )
            on_input(h, lambda x, n=name: self._on_log(x, n))
        self.gui_setting = gui.add_markdown("")
        self.gui_presets.on_click(lambda e: self._on_preset(e.target.value))
        on_input(self.gui_controller, self._on_controller)

    def label_of(self, controller: str) -> str:
        """The menu entry of law `controller` (a law registered after this page: its name)."""
        return next((k for k, c in self.menu.items() if c == controller), controller)

    def show(self, s) -> None:
        """Show the world's `Setting`: its law, the fields of its parameters, its line."""
        self.shown = s
        ranges = law_ranges(s.law)
        for name, h in self.gui_params.items():
            on = name in ranges
            if on:
                unit, lo, hi = ranges[name]
                h.set_range(lo, hi, unit)
                h.set_value(param_value(s, name))
            if h.visible != on:
                h.visible = on
        for name, h in self.gui_log.items():
            on = name in ranges
            if on:
                x = param_value(s, name)
                lo, hi, _ = LOG_SLIDERS[name]
                h.value = min(max(math.log10(x), lo), hi) if x > 0 else lo
            if h.visible != on:
                h.visible = on
        self.gui_controller.value = self.label_of(s.controller)
        self.gui_setting.content = setting_line(s)

    def _on_preset(self, name: str) -> None:
        if name not in PRESETS:
            return self.ctx.refuse("preset", name, PRESETS)

        def apply(w) -> None:
            w.set_setting(get_setting(w.device.name, name, w.experiment))

        self.ctx.submit(apply, f"preset {name}: ")

    def _on_controller(self, label: str) -> None:
        c = self.menu.get(label)
        if c is None:
            return self.ctx.refuse("controller", label, self.menu)
        self.ctx.submit(lambda w: w.set_setting(w.setting.with_(controller=c)), "controller: ")

    def _on_log(self, x: float, name: str) -> None:
        lo, hi, _ = LOG_SLIDERS[name]
        if not (finite(x) and lo <= x <= hi):
            return self.ctx.refuse(f"log10 {name}", x, (f"[{lo:g}, {hi:g}]",))
        self.set_param(name, float(f"{10.0**x:.3g}"))

    def _range(self, name: str) -> tuple[str, float, float] | None:
        """(unit, low, high) of `name` under the law shown (all laws' if none is shown yet);
        None if that law has no such parameter."""
        if self.shown is None:
            return self.fields.get(name)
        return law_ranges(self.shown.law).get(name)

    def set_param(self, name: str, value: float) -> None:
        rng = self._range(name)
        if rng is None:
            law = self.shown.law
            self.ctx.show_error(f"{law.label} has no parameter {name}")
            return
        unit, lo, hi = rng
        if not (finite(value) and lo <= value <= hi):
            self.ctx.show_error(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self.ctx.submit(lambda w: w.set_setting(w.setting.with_(**{name: value})), f"{name}: ")
