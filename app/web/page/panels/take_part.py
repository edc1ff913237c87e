"""The page's "Take part" folder: the paper's protocol, taken by the person at the page.

"Take part" starts the protocol (app/realtime/protocol.py) of the class's
experiment (`serve --class DIR`), or without a class of the tab's own: III or
IV on device B, I or II on device A (free play: that device's positioning).
The tab is switched to the experiment's device and task first if it shows
another. "Run it with a virtual participant" lets the autopilot's virtual
participant take it (kind "virtual"), to show the flow before a class starts.
While it runs the page is the paper's screen: the other folders are hidden,
the forces, proxy and hand are not drawn, and this folder says "setting
hidden" and "trial 7 of 36". Stop (or any other choice, or closing the tab)
abandons the run. At the end the participant's own means per setting are
shown, and, with a class, where the trials went (`show_pooled`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from app.realtime import protocol
from app.web.page.context import PageContext
from scenes.presets import get_experiment

PSEUDO_HAPTICS = (
    "You drag a simulated handle with a mouse or a finger (pseudo-haptics): the "
    "guidance moves the dot, not your hand, unlike the paper's robots."
)
UNITS = {"T": "s", "D": "mm", "L": "log10 m"}
SCALE = {"T": 1.0, "D": 1e3, "L": 1.0}


class ProtocolPanel:
    """The Take part controls of one page (built inside its open GUI folder).

    class_experiment: the class's experiment (`serve --class`), or None (the tab's
    own); on_finish: given each finished run on the batch's thread (the tab's);
    next_virtual: the class's numbering of its virtual participants
    (`ClassDir.next_virtual`), or None (the process's, without a class); spool_dir:
    the protocol's (the class's folder, or None).
    """

    def __init__(self, ctx: PageContext, class_experiment: str | None = None, on_finish=None,
                 next_virtual: Callable[[], int] | None = None,
                 spool_dir=None) -> None:  # fmt: skip
        self.ctx = ctx
        self.spool_dir = spool_dir  # where a run's samples go as they come (the class's folder)
        self.class_experiment = class_experiment
        self.on_finish = on_finish
        self.next_virtual = next_virtual
        gui = ctx.gui
        what = f"Experiment {class_experiment}" if class_experiment else "this experiment"
        self.gui_intro = gui.add_markdown(
            f"Take the paper's protocol of {what}: practice, then every setting at every "
            f"target, in a random order; the setting is hidden. {PSEUDO_HAPTICS}"
        )
        self.gui_start = gui.add_button(
            "Take part",
            color="green",
            hint="you at the page drag the handle, trial after trial; Stop or any other "
            "choice abandons the run",
        )
        self.gui_virtual = gui.add_button(
            "Run it with a virtual participant",
            hint="the autopilot's virtual participant takes the protocol (kind virtual: "
            "kept out of the class's statistics)",
        )
        self.gui_stop = gui.add_button("Stop", color="red", visible=False)
        self.gui_line = gui.add_markdown("")
        self._shown = None  # the run shown (a ProtocolView)
        self._pooled: dict[int, str] = {}  # run serial -> where its trials went
        self.gui_start.on_click(lambda e: self.start("human"))
        self.gui_virtual.on_click(lambda e: self.start("virtual"))
        self.gui_stop.on_click(lambda e: self.ctx.stop())

    def experiment(self) -> str | None:
        """The experiment Take part runs now: the class's, or the tab's own."""
        if self.class_experiment is not None:
            return self.class_experiment
        v = self.ctx.view
        return v.experiment if v is not None else None

    def start(self, kind: str) -> None:
        """A button: run the protocol on this tab's session (switching its world first
        if it is not the experiment's)."""
        name = self.experiment()
        if self.ctx.view is None or name is None:
            return
        exp = get_experiment(name)
        on_finish, index, spool_dir = self.on_finish, None, self.spool_dir
        if kind == "virtual" and self.next_virtual is not None:
            try:  # the class's next one, under its folder's lock (here: not on the loop)
                index = self.next_virtual()
            except (OSError, ValueError) as exc:
                return self.ctx.show_error(f"take part: {exc}")
        self.ctx.submit_on(exp.device, exp.task,
                           lambda w: protocol.start(w, kind=kind, index=index, on_finish=on_finish,
                                                    spool_dir=spool_dir),
                           "take part: ", setting="C0")  # fmt: skip

    # ----------------------------------------------------------- from the session

    def show(self, p) -> None:
        """The buttons and the line for run `p` (a `ProtocolView`, or None)."""
        running = p is not None and p.status == "running"
        self.gui_start.visible = self.gui_virtual.visible = not running
        self.gui_stop.visible = running
        self._shown = p
        pooled = self._pooled.get(p.serial) if p is not None else None
        self.gui_line.content = progress_text(p) + (f"\n\n{pooled}" if pooled else "")

    def show_pooled(self, serial: int, text: str) -> None:
        """Where finished run `serial`'s trials went (on the refresh thread: the tab posts it)."""
        self._pooled[serial] = text
        p = self._shown
        if p is not None and p.serial == serial:
            self.show(p)


def progress_text(p) -> str:
    """The Take part line of run `p` (a `ProtocolView`, or None)."""
    if p is None:
        return ""
    who = "a virtual participant" if p.kind == "virtual" else "you"
    if p.status == "running":
        block = "practice" if p.block == "practice" else "measured"
        return (
            f"**Trial {p.trial} of {p.trials}** ({block}, Experiment {p.experiment}, {who}) "
            "· **setting hidden**"
        )
    if p.status == "abandoned":
        why = f" ({p.note})" if p.note else ""
        return f"Abandoned after {p.trial} of {p.trials} trials{why}: nothing was kept."
    return f"Done: {p.trials} trials of Experiment {p.experiment} ({who}).\n\n" + means_table(p)


def means_table(p) -> str:
    """The participant's own mean and sd per setting, as a Markdown table (revealed now)."""
    if not p.means:
        return "_No measured trial ended (all timed out)._"
    cells: dict[str, dict[str, str]] = {}
    for setting, m, mean, sd, n in p.means:
        k = SCALE[m]
        sd_text = "" if math.isnan(sd) else f" ± {sd * k:.3g}"
        cells.setdefault(setting, {})[m] = f"{mean * k:.3g}{sd_text} ({n})"
    measures = [m for m in UNITS if any(m in c for c in cells.values())]
    lines = ["| setting | " + " | ".join(f"{m} ({UNITS[m]})" for m in measures) + " |",
             "|---" * (len(measures) + 1) + "|"]  # fmt: skip
    for setting, c in cells.items():
        lines.append(f"| {setting} | " + " | ".join(c.get(m, "-") for m in measures) + " |")
    return "\n".join(lines) + "\n\nmean ± sd (trials)"


def protocol_key(p) -> tuple | None:
    """What of run `p` the folder shows (it changes with it)."""
    return None if p is None else p.key
