"""A virtual participant: a driver that moves the hand like a person would.

It sees only what a participant sees (the target or the red dot, the blue
tool dot with a visual delay) and knows the protocol (home, targets, the
drawn Lissajous path, the start beep). It never reads the controller or the
setting: the same model runs every setting C0-C5.

Body: the arm of scenes/arm.py. The motor command is a pointer u(t), the
arm's equilibrium point (Feldman 1986; Flash 1987), through the neuromuscular
lag tau_s = tau_n / 2 (tau_n 0.05-0.14 s, Kikuuwe et al. 2008, Sec. II); the
hand is a mass held to it by the arm's stiffness and damping and grips the
tool, so the robot's force moves the hand too. Its mass and co-contraction
are drawn per participant (`RANGES`); `feedforward=`, `arm=`, `grip=` and
`cocontraction=` choose otherwise (`ParticipantParams.arm_params`; the
sweep's `--arm` and `--grip`).

Positioning (Exp. I, III). A reaction time t_r after the start beep
(choice reaction, Hick 1952) the pointer makes a minimum-jerk primary
sub-movement (Flash & Hogan 1985) of duration d_1 (Fitts 1954, scaled by the
index of difficulty ID = log2(2 A / W) relative to Exp. III), aimed with a
gain a_g <= 1 (primary movements undershoot, Elliott, Helsen & Chua 2001):

    r(t) = r_0 + (r_1 - r_0) (10 u^3 - 15 u^4 + 6 u^5),  u = (t - t_0) / d

    r_1 = r_0 + a_g (target - r_0) + n,   n ~ N(0, (c_e a_g |target - r_0| + s_0)^2 I)

(signal-dependent endpoint noise, Harris & Wolpert 1998; Meyer et al. 1988).
Visual feedback: the participant sees the tool tau_v late (visuomotor
latency 0.10-0.18 s, Keele & Posner 1968; Saunders & Knill 2003). Once a
sub-movement's plan is over and the seen tool has come to rest (seen speed
< V_SETTLE, or after tau_v + MAX_EXTRA_WAIT), if the seen error
e = target - p(t - tau_v) exceeds the visual threshold theta (a fraction of
the clearance between the dots, (target diameter - tool diameter) / 2) a
corrective minimum-jerk sub-movement of duration d_c moves the pointer on
from the last plan end by a gain g <= 1 of the seen error, or, if the dot
went past the target (e points back against the last sub-movement), lets go
of the push and re-aims from the dot seen:

    r_1' = r_1 + g e + n               (e . (r_1 - r_0) >= 0: push on)
    r_1' = p(t - tau_v) + g e + n      (otherwise: re-aim from the dot)
    n ~ N(0, (c_e g |e| + s_0)^2 I)

(a correction aims from where the hand is to the target, Crossman &
Goodeve 1983; Meyer et al. 1988. Pushing on lets the grip build up the
force that breaks static friction on device A; re-aiming after an
overshoot keeps that force from driving stick-slip hunting.) These are the
corrective sub-movements near the target.

The grip feels the handle (`feel`; `scenes.feel`, tau_p late): a slip past
a correction's plan lets go of the push, a handle felt stuck is pushed on at
once, and one felt to move makes the next correction aim from the handle felt,
r_1' = p(t - tau_p) + g e + n. `planned_push`: the arm is told the plan's
direction and pushes the learned friction along it (`scenes.arm.learned_load`).

Tracking (Exp. II, IV): pursuit with the path drawn, the crossover model
(`scenes.pursuit`).

Motor noise (both tasks): the pointer gets an Ornstein-Uhlenbeck noise of
correlation time tau_o and stationary sd s_h (1 + |r'| / V_REF) per axis:
postural drift / tremor at rest, growing with the planned speed
(signal-dependent noise, Harris & Wolpert 1998).

Every parameter is drawn per participant, uniformly from `RANGES`
(scenes/participant_params.py), by a numpy Generator; the same Generator
then draws that participant's noise.
Same seed, same participant, same movements.
"""

from __future__ import annotations

import math

import numpy as np

from .arm import DEFAULT_FEEDFORWARD
from .feel import MOTION_THRESHOLD, moved, slipped, stuck  # noqa: F401  (re-exported)
from .participant_params import (  # noqa: F401  (the participant's names, re-exported)
    FEEL_RANGES,
    FEEL_STREAM,
    RANGES,
    ParticipantParams,
    draw_params,
    participant_rng,
)
from .profiles import min_jerk
from .pursuit import Pursuit

# Seen speed below which the tool counts as at rest before a correction, m/s.
V_SETTLE = 0.01
# Longest extra wait for the tool to come to rest, beyond tau_v, s.
MAX_EXTRA_WAIT = 0.3
# Window over which the seen speed is estimated, s.
SPEED_WINDOW = 0.02
# Planned speed at which the motor noise has doubled, m/s.
V_REF = 0.1
# Index of difficulty log2(2 A / W) of Exp. III (A = 0.10 m, W = 0.005 m), bits.
ID_REF = math.log2(2 * 0.10 / 0.005)
# Noise is drawn in blocks of this many samples (cheap per step).
_NOISE_BLOCK = 4096
# The default model of a person, chosen by the criteria (docs/person.md, "The last millimetre"):
# the grip feels the handle, and the learned friction is pushed along every plan.
DEFAULT_FEEL = DEFAULT_PLANNED_PUSH = True


class VirtualParticipant:
    """A driver `participant(world)` (see the module docstring for the model).

    Reads only: world.t, world.T, world.task (phase, trial_time, home, targets,
    target, geometry), world.device.position() (seen and felt late) and .name (to
    grip device A or B). Writes only world.hand (grab, set_target, params).
    `submovements` counts the current trial's primary and corrections."""

    def __init__(
        self,
        params: ParticipantParams,
        rng: np.random.Generator,
        *,
        feedforward: bool = DEFAULT_FEEDFORWARD,
        arm: str | None = None,
        grip: float = 1.0,
        cocontraction: float | None = None,
        feel: bool = DEFAULT_FEEL,
        planned_push: bool = DEFAULT_PLANNED_PUSH,
        **effort: float,
    ) -> None:
        if not (grip > 0.0 and math.isfinite(grip)):
            raise ValueError(f"grip must be a finite number > 0, got {grip!r}")
        for name, v in (("feel", feel), ("planned_push", planned_push)):
            if not isinstance(v, bool):
                raise ValueError(f"{name} must be True or False, got {v!r}")
        self.params = params
        self.rng = rng
        self.feel, self.planned_push = feel, planned_push
        self.arm_choice = {
            "feedforward": feedforward,
            "arm": arm,
            "grip": grip,
            "cocontraction": cocontraction,
            **effort,
        }
        params.arm_params("B", **self.arm_choice)  # a bad choice raises here, not mid-run
        self._hand = None
        self._dt = 0.0
        self._noise: list[float] = []
        self._ni = 0
        self._nx = self._ny = 0.0
        self._beep = math.nan
        self._buf: list[tuple[float, float]] = []  # tool positions seen this trial
        self._nv = 0  # visual delay, samples
        self._np = 0  # proprioceptive delay, samples
        self._nw = 1  # speed window, samples
        self._last = (math.nan, math.nan)  # the plan's pointer (no noise) a sample ago
        self.submovements = 0
        self._new_trial()

    @classmethod
    def from_seed(cls, seed: int, index: int = 0, **choice) -> VirtualParticipant:
        """Participant `index` of cohort `seed`; `choice`: feel, planned_push and the arm's
        feedforward, arm, grip, cocontraction (see `ParticipantParams.arm_params`)."""
        rng = participant_rng(seed, index)
        params = draw_params(rng, participant_rng(seed, index, FEEL_STREAM))
        return cls(params, rng, **choice)

    # -- per-trial state --------------------------------------------------------
    def _new_trial(self) -> None:
        self._sub: tuple[float, float, float, float, float, float] | None = None
        self._plan_end = math.nan
        # the correction's intended displacement (None for the primary movement), the
        # handle felt at its start, and what the grip still watches for
        self._push: tuple[float, float] | None = None
        self._felt0 = (0.0, 0.0)
        self._stuck_check = self._slip_watch = False
        self._pursuit: Pursuit | None = None
        self._buf.clear()
        self.submovements = 0

    def _set_step(self, dt: float) -> None:
        """The per-step constants for the world's sample interval dt (s)."""
        self._dt = dt
        a = math.exp(-dt / self.params.noise_time)
        self._ou_a, self._ou_b = a, math.sqrt(1.0 - a * a)
        self._nv = int(round(self.params.visual_delay / dt))  # visual delay, samples
        self._np = int(round(self.params.proprioceptive_delay / dt))
        self._nw = max(1, int(round(SPEED_WINDOW / dt)))  # speed window, samples

    def _unit_noise(self) -> tuple[float, float]:
        """Next step of a unit-variance Ornstein-Uhlenbeck pair (correlation time tau_o)."""
        i = self._ni
        if i >= len(self._noise):
            self._noise = self.rng.standard_normal(2 * _NOISE_BLOCK).tolist()
            i = 0
        self._ni = i + 2
        a, b = self._ou_a, self._ou_b
        self._nx = nx = a * self._nx + b * self._noise[i]
        self._ny = ny = a * self._ny + b * self._noise[i + 1]
        return nx, ny

    def _seen(self, n: int) -> tuple[float, float]:
        """Tool position n samples ago (the oldest one this trial if earlier)."""
        buf = self._buf
        return buf[max(0, len(buf) - 1 - n)]

    # -- the driver -----------------------------------------------------------
    def __call__(self, world) -> None:
        hand, task = world.hand, world.task
        if hand is not self._hand:
            hand.params = self.params.arm_params(world.device.name, **self.arm_choice)
            self._hand = hand
        t = world.t
        if self._dt <= 0.0:  # the first sample: take the world's step T, grip at home
            self._set_step(world.T)
            if not hand.gripping:
                hand.grab(task.home)
            return
        if not hand.gripping:
            hand.grab(task.home)
        beep = task.t_beep
        if beep != self._beep:
            self._beep = beep
            self._new_trial()
        self._buf.append(world.device.position())
        phase = task.phase
        if phase == "reach":
            rx, ry, speed = self._reach(task, t - beep)
        elif phase == "track":
            rx, ry, speed = self._track(task, t - beep)
        else:
            (rx, ry), speed = task.home, 0.0
        intent = (0.0, 0.0)
        if speed > 0.0 and self.planned_push:  # along the planned motion (no noise)
            dx, dy = rx - self._last[0], ry - self._last[1]
            n = math.hypot(dx, dy)
            if n > 0.0:
                intent = (dx / n, dy / n)
        self._last = (rx, ry)
        nx, ny = self._unit_noise()
        s = self.params.hold_noise * (1.0 + speed / V_REF)
        hand.set_target(rx + s * nx, ry + s * ny, intent)

    # -- positioning ----------------------------------------------------------
    def _submovement(
        self,
        t0: float,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        d: float,
        amp: float,
        push: tuple[float, float] | None = None,
    ) -> None:
        """Plan a minimum-jerk sub-movement from (x0, y0) to (x1, y1) of duration d,
        with endpoint noise of sd c_e amp + s_0 (amp: the intended movement, m). `push`:
        a correction's intended displacement of the handle, which the grip watches
        (`_felt`); None for the primary movement."""
        p = self.params
        sd = p.endpoint_noise * amp + p.noise_floor
        zx, zy = self.rng.standard_normal(2)
        self._sub = (t0, x0, y0, x1 + sd * zx, y1 + sd * zy, d)
        self._plan_end = t0 + d
        self.submovements += 1
        if self.feel:
            self._felt0 = self._seen(self._np)  # the handle felt as the plan begins
            if push is not None:
                self._push = push
                self._stuck_check = self._slip_watch = True

    def _theta(self, geo) -> float:
        """The visual threshold (m): a share of the clearance between the dots."""
        clearance = 0.5 * (geo.target_diameter - geo.tool_diameter)
        return self.params.threshold * (clearance if clearance > 0.0 else geo.tolerance)

    def _felt(self, tt: float, task) -> bool:
        """The grip during and after a correction (`scenes.feel`): a slip lets go of the
        push (the pointer to the handle felt); a handle felt stuck at the plan's end is
        pushed on at once by the same displacement while what is seen still asks for it
        (the dot seen off the target, on the push's side). True when it planned."""
        push, felt0, felt = self._push, self._felt0, self._seen(self._np)
        t0, x0, y0, x1, y1, d = self._sub
        if self._slip_watch and slipped(push, felt0, felt):
            self._slip_watch = self._stuck_check = False
            self._sub = (t0, x0, y0, *felt, max(tt - t0, 1e-9))  # held there from now on
            self._plan_end = tt
            return False
        if not self._stuck_check or tt - self._plan_end < self.params.proprioceptive_delay:
            return False
        self._stuck_check = False
        if not stuck(push, felt0, felt):
            return False
        px, py = push
        (gx, gy), (sx, sy) = task.targets[task.target], self._seen(self._nv)
        ex, ey = gx - sx, gy - sy
        if ex * px + ey * py <= 0.0 or math.hypot(ex, ey) <= self._theta(task.geometry):
            return False  # the picture says it is there, or past: vision takes over
        d_c = self.params.correction_duration
        self._submovement(tt, x1, y1, x1 + px, y1 + py, d_c, math.hypot(px, py), push)
        return True

    def _reach(self, task, tt: float) -> tuple[float, float, float]:
        p = self.params
        gx, gy = task.targets[task.target]
        if self._sub is None:
            hx, hy = task.home
            if tt < p.reaction:
                return hx, hy, 0.0
            geo = task.geometry
            amp = math.hypot(gx - hx, gy - hy)
            d1 = p.primary_duration
            if amp > 0.0 and geo.target_diameter > 0.0:
                d1 *= max(math.log2(2.0 * amp / geo.target_diameter), 1.0) / ID_REF
            ax, ay = hx + p.aim_gain * (gx - hx), hy + p.aim_gain * (gy - hy)
            self._submovement(tt, hx, hy, ax, ay, d1, p.aim_gain * amp)
        if self._push is not None and self._felt(tt, task):
            return self._sub[1], self._sub[2], 0.0
        t0, x0, y0, x1, y1, d = self._sub
        u = (tt - t0) / d
        if u < 1.0:
            a, da = min_jerk(u)
            return x0 + a * (x1 - x0), y0 + a * (y1 - y0), da * math.hypot(x1 - x0, y1 - y0) / d
        # The plan is over: look (tau_v late) and correct if the dot is off the target.
        waited = tt - self._plan_end
        if waited < p.visual_delay:
            return x1, y1, 0.0
        sx, sy = self._seen(self._nv)
        ex, ey = gx - sx, gy - sy
        theta = self._theta(task.geometry)
        if ex * ex + ey * ey <= theta * theta:
            return x1, y1, 0.0
        if waited < p.visual_delay + MAX_EXTRA_WAIT:
            qx, qy = self._seen(self._nv + self._nw)
            if math.hypot(sx - qx, sy - qy) > V_SETTLE * self._nw * self._dt:
                return x1, y1, 0.0  # the dot still moves: wait and see
        g = p.correction_gain
        amp = g * math.hypot(ex, ey)
        fx, fy = self._seen(self._np)
        if self.feel and moved(self._felt0, (fx, fy)):
            nx, ny = fx + g * ex, fy + g * ey  # it was felt to move: aim from the handle felt
        elif ex * (x1 - x0) + ey * (y1 - y0) < 0.0:
            # The dot went past the target: stop pushing, re-aim from the dot seen.
            nx, ny = sx + g * ex, sy + g * ey
        else:
            nx, ny = x1 + g * ex, y1 + g * ey  # push on from the last plan
        self._submovement(tt, x1, y1, nx, ny, p.correction_duration, amp, (g * ex, g * ey))
        return x1, y1, 0.0

    # -- tracking -------------------------------------------------------------
    def _track(self, task, tt: float) -> tuple[float, float, float]:
        if self._pursuit is None:
            self._pursuit = Pursuit(self.params, task.geometry, self._dt)
        return self._pursuit.step(tt, self._seen(self._nv))
