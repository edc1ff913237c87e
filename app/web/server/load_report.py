"""What one `DemoServer` reports about its load: its sessions and their timing.

`load_report(server, last)` is what `/stats.json` shows of this server: the port, pid,
session count and, per session, its `SessionStats` fields plus `fps` (its page's
frames a second, app/web/page/status_line.py `FrameRate`) and `lag_p99`
(`Session.lag_percentile(99, last)`: over the batches of the last `last` s
of wall time when given, else over the session's last 12000 batches, 60 s
at 200 Hz).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

from app.realtime.session import BATCH_PERIOD
from app.realtime.timing import LAG_WINDOW

LAG_HISTORY_S = LAG_WINDOW * BATCH_PERIOD  # the longest /stats.json?last=S: the lags kept, s


def _finite(x: object) -> object:
    return None if isinstance(x, float) and not math.isfinite(x) else x


def session_stats(tab_id: int, session: object, last: float | None,
                  fps: float | None = None) -> dict:  # fmt: skip
    """One session's line of /stats.json; `fps`: its page's frames a second."""
    st = dataclasses.asdict(session.stats)
    st["lag_p99"] = float(session.lag_percentile(99, last)) if st["batches"] else None
    st["fps"] = fps
    return {"tab": tab_id, **{k: _finite(v) for k, v in st.items()}}


def load_report(server, last: float | None = None) -> dict[str, object]:
    """One `DemoServer`'s load: port, pid, n_sessions (seats taken, tabs still starting
    included), sessions (per started tab)."""
    n_sessions = len(server.seats.addresses())
    sessions = []
    for cid, tab in list(server.tabs.items()):
        try:
            sessions.append(session_stats(cid, tab.session, last, tab.page.frame_rate.fps))
        except Exception:  # a tab closing meanwhile
            continue
    return {
        "port": server.port,
        "pid": os.getpid(),
        "n_sessions": n_sessions,
        "sessions": sessions,
    }


def worker_entry(
    number: int,
    *,
    state: str,
    pid: int | None,
    port: int | None,
    share: int,
    n_sessions: int,
    sessions: list,
    generation: int = 0,
    restarts: int = 0,
    last_exit: str | None = None,
    fresh: bool = True,
    report_age_s: float | None = 0.0,
    pending: int = 0,
) -> dict[str, object]:
    """One worker's entry of /stats.json: its process, its seats and its sessions."""
    return {
        "worker": number,
        "state": state,
        "pid": pid,
        "port": port,
        "generation": generation,
        "restarts": restarts,
        "last_exit": last_exit,
        "fresh": fresh,
        "report_age_s": report_age_s,
        "share": share,
        "pending": pending,
        "n_sessions": n_sessions,
        "sessions": sessions,
    }


def stats_of(workers: list[dict], max_sessions: int, last: float | None) -> dict:
    """/stats.json: every worker's entry (`worker_entry`) and the sessions of all."""
    return {
        "time": time.time(),
        "last_s": last,
        "max_sessions": max_sessions,
        "n_sessions": sum(w["n_sessions"] for w in workers),
        "workers": workers,
    }


def one_server_stats(server, max_sessions: int, last: float | None) -> dict:
    """/stats.json of `serve --workers 1`: the format of `serve --workers N`, its one
    worker being this process."""
    r = load_report(server, last)
    worker = worker_entry(
        1,
        state="ready",
        pid=r["pid"],
        port=r["port"],
        share=max_sessions,
        n_sessions=r["n_sessions"],
        sessions=r["sessions"],
    )
    return stats_of([worker], max_sessions, last)
