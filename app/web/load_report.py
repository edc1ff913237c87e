"""What one `DemoServer` reports about its load: its sessions and their timing.

`LoadReporter(server)` watches the server's tabs (a session hook, a close
hook, a connect callback): it counts the clients that connect and keeps each
session's last `LAG_RING` batch lags with their times (a listener on the
session, one entry per batch; at least `LAG_HISTORY_S` of them).
`report(last)` is what `/stats.json` shows of this server: the port, pid,
session count and, per session, its `SessionStats` fields plus `lag_p99` (over
the last `last` s when given, else over the session's own lag window,
`Session.lag_percentile(99)`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np

LAG_HISTORY_S = 60.0  # the longest /stats.json?last=S, s
LAG_RING = 16384  # batch lags kept per session (80 s of 5 ms batches), > LAG_HISTORY_S


class _Lags:
    """A session listener: the lag of each new batch and the wall time it was seen, in a
    ring of `LAG_RING` batches (numpy: cheap to write on the loop thread, cheap to read)."""

    def __init__(self, session: object) -> None:
        self.session = session
        self._batches = -1
        self._t = np.full(LAG_RING, -np.inf)  # monotonic time of each entry, s
        self._lag = np.zeros(LAG_RING)
        self._n = 0

    def __call__(self, samples: list) -> None:  # on the loop thread, after each batch
        st = self.session.stats
        if st.batches == self._batches:
            return  # no new batch (paused, or re-synced)
        self._batches = st.batches
        i = self._n % LAG_RING
        self._lag[i] = st.lag
        self._t[i] = time.monotonic()
        self._n += 1

    def percentile(self, q: float, last: float) -> float | None:
        """Percentile q of the lags of the batches in the last `last` s; None if none."""
        t, lag = self._t.copy(), self._lag.copy()
        recent = lag[t >= time.monotonic() - last]
        return float(np.percentile(recent, q)) if recent.size else None


def _finite(x: object) -> object:
    return None if isinstance(x, float) and not math.isfinite(x) else x


def session_stats(tab_id: int, session: object, lags: _Lags | None, last: float | None) -> dict:
    """One session's line of /stats.json."""
    st = dataclasses.asdict(session.stats)
    if last is None or lags is None:
        st["lag_p99"] = float(session.lag_percentile(99))
    else:
        st["lag_p99"] = lags.percentile(99, last)
    return {"tab": tab_id, **{k: _finite(v) for k, v in st.items()}}


class LoadReporter:
    """The load of one `app.web.server.DemoServer`, for its parent or its /stats.json."""

    def __init__(self, server: object) -> None:
        self.server = server
        self.connects = 0  # clients seen connecting (settles the front's pending redirects)
        self._lags: dict[int, _Lags] = {}
        server.session_hooks.append(self._watch)
        server.close_hooks.append(self._unwatch)
        server.viser.on_client_connect(self._count)

    async def _count(self, client) -> None:
        self.connects += 1

    def _watch(self, tab: object) -> None:
        lags = _Lags(tab.session)
        self._lags[tab.client.client_id] = lags
        tab.session.add_listener(lags)

    def _unwatch(self, tab: object) -> None:
        lags = self._lags.pop(tab.client.client_id, None)
        if lags is not None:
            tab.session.remove_listener(lags)

    def report(self, last: float | None = None) -> dict[str, object]:
        """port, pid, n_sessions, connects, addresses (of the sessions), sessions (per tab)."""
        server = self.server
        tabs = list(server.tabs.items())
        sessions = []
        for cid, tab in tabs:
            try:
                sessions.append(session_stats(cid, tab.session, self._lags.get(cid), last))
            except Exception:  # a tab closing meanwhile
                continue
        return {
            "port": server.port,
            "pid": os.getpid(),
            "n_sessions": len(tabs),
            "connects": self.connects,
            "addresses": list(server.addresses.values()),
            "sessions": sessions,
        }


def one_server_stats(reporter: LoadReporter, max_sessions: int, last: float | None) -> dict:
    """/stats.json of `serve --workers 1`: the format of `app.web.workers.WorkerPool.stats`,
    its one worker being this process."""
    r = reporter.report(last)
    worker = {
        "worker": 1,
        "state": "ready",
        "pid": r["pid"],
        "port": r["port"],
        "generation": 0,
        "restarts": 0,
        "last_exit": None,
        "fresh": True,
        "report_age_s": 0.0,
        "share": max_sessions,
        "pending": 0,
        "n_sessions": r["n_sessions"],
        "sessions": r["sessions"],
    }
    return {
        "time": time.time(),
        "last_s": last,
        "max_sessions": max_sessions,
        "n_sessions": r["n_sessions"],
        "workers": [worker],
    }
