"""The recording schema (Contract 3 of the design, documented in docs/recordings.md).

    timeline `sim_time` (duration, integer ns = round(t * 1e9))
    signals/p, p_d, p_s, e, f, h   rr.Scalars [x, y], every sample, SI units
    signals/tau                    rr.Scalars [tau1, tau2] (linkage devices only)
    signals/saturated              rr.Scalars [0 or 1], every sample
    session                        the settings, static (rr.AnyValues + a rr.TextDocument)
    session/changes                settings changed mid-session, on sim_time
    trials                         rr.TextLog + rr.AnyValues (event, trial, metrics) per
                                   trial start / end, on sim_time
    trials/active                  rr.Scalars [1 inside a trial, 0 outside]

and, for the teaching layout only (`app/telemetry/blueprint.py`, `app/telemetry/plots.py`):

    derived/norms      rr.Scalars [|f|, |e|], every DERIVED_EVERY-th sample
    limits             rr.Scalars [F, -F, F/K, -F/K, F_tau, -F_tau] at each batch's end and
                       at setting changes (NaN where the controller has no such limit)
    workspace/paths    rr.LineStrips2D: the p, p_s, p_d paths, one decimated piece per batch
    workspace/now      rr.Points2D: tool, proxy and desired position at each batch's end

Entity paths and the columns of `scenes.sample.FIELDS` they come from; no rerun here.
"""

from __future__ import annotations

import numpy as np

from scenes.sample import FIELDS

DEFAULT_MAX_BYTES = 200_000_000  # one .rrd's cap, bytes (about 10 min at 1600 Hz)
TIMELINE = "sim_time"

# Entity path of each two-component signal -> its two columns in `FIELDS`.
SIGNALS: dict[str, tuple[str, str]] = {
    "signals/p": ("px", "py"),
    "signals/p_d": ("pdx", "pdy"),
    "signals/p_s": ("psx", "psy"),
    "signals/e": ("ex", "ey"),
    "signals/f": ("fx", "fy"),
    "signals/h": ("hx", "hy"),
}
TAU = "signals/tau"
SATURATED = "signals/saturated"
SCHEMA_ENTITIES: tuple[str, ...] = (*SIGNALS, TAU, SATURATED)
DERIVED = "derived/norms"
LIMITS = "limits"

COLUMN = {name: i for i, name in enumerate(FIELDS)}  # column index of each FIELDS name
SIGNAL_COLUMNS = {path: [COLUMN[a], COLUMN[b]] for path, (a, b) in SIGNALS.items()}
TAU_COLUMNS = [COLUMN["tau1"], COLUMN["tau2"]]


def sim_time_ns(t: np.ndarray | float) -> np.ndarray:
    """Sim time in s -> integer ns on the `sim_time` timeline (round to nearest)."""
    return np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)
