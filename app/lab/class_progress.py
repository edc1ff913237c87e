"""Who in a class is running the protocol now, and at which trial: never their setting.

Each tab of a class server that runs the paper's protocol keeps one small file in
DIR/.running (`ProgressFile`, written by the tab's page refresh when its trial
changes, and every `HEARTBEAT_S` s): `{"pid", "kind", "trial", "trials", "block"}`,
nothing else. The file goes when the run ends, is abandoned, or the tab closes.
Every server on DIR (one, the workers of `serve --workers N`, several serves) writes
there, and the class view reads them all (`running`). A file whose process is gone
(a kill) or that was not rewritten for `STALE_S` s is not counted, and removed.
"""

from __future__ import annotations

import json
import logging
import os
import secrets
import time
from dataclasses import asdict, dataclass
from pathlib import Path

log = logging.getLogger(__name__)

RUNNING = ".running"  # DIR's folder of the running tabs' progress files
HEARTBEAT_S = 20.0  # a running tab's file is rewritten at least this often, s
STALE_S = 120.0  # a file not rewritten for this long is a tab that is gone, s
SAVING = "saving"  # the block of a finished run that its class folder is writing


@dataclass(frozen=True)
class Progress:
    """Where one participant's run is: trial `trial` of `trials` (1-based, practice
    included), its `block` ("practice", "main", or `SAVING`: finished, being written)
    and `kind` ("human" or "virtual")."""

    kind: str
    trial: int
    trials: int
    block: str


def progress_of(protocol) -> Progress | None:
    """The `Progress` of a tab's `ProtocolView` (app/realtime/protocol.py), None unless
    it runs. Only these four fields are taken: the setting never is."""
    if protocol is None or protocol.status != "running":
        return None
    return Progress(protocol.kind, int(protocol.trial), int(protocol.trials), protocol.block)


class ProgressFile:
    """One tab's file in `folder`/.running (one thread: the tab's refresh)."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / RUNNING / f"{secrets.token_hex(8)}.json"
        self._shown: Progress | None = None
        self._written = 0.0  # time.monotonic() of the last write
        self._failed = False  # said once in the log

    def show(self, progress: Progress | None, now: float | None = None) -> None:
        """The tab's run as of now (None: none runs): written when it changed or is due."""
        now = time.monotonic() if now is None else now
        if progress is None:
            if self._shown is not None:
                self.close()
            return
        if progress == self._shown and now - self._written < HEARTBEAT_S:
            return
        try:
            self.path.parent.mkdir(exist_ok=True)
            tmp = self.path.with_name(f".{self.path.name}.tmp")
            tmp.write_text(json.dumps({"pid": os.getpid(), **asdict(progress)}), "utf-8")
            os.replace(tmp, self.path)
        except OSError as exc:
            if not self._failed:
                log.warning("class progress %s not written: %s", self.path, exc)
            self._failed = True
        self._shown, self._written = progress, now

    def close(self) -> None:
        """The run is over (or the tab gone): its file goes."""
        self._shown = None
        try:
            self.path.unlink(missing_ok=True)
        except OSError as exc:
            log.warning("class progress %s not removed: %s", self.path, exc)


def running(folder: Path, now: float | None = None) -> list[Progress]:
    """The runs in progress in `folder`, by trial (most advanced first). Files of dead
    processes, stale, or unreadable ones are not counted (and removed)."""
    now = time.time() if now is None else now
    found = []
    try:
        entries = list((Path(folder) / RUNNING).glob("[!.]*.json"))
    except OSError:
        return []
    for entry in entries:
        progress = _read(entry, now)
        if progress is None:
            entry.unlink(missing_ok=True)
        else:
            found.append(progress)
    return sorted(found, key=lambda p: (-p.trial, p.kind))


def _read(entry: Path, now: float) -> Progress | None:
    try:
        if now - entry.stat().st_mtime > STALE_S:
            return None
        data = json.loads(entry.read_text("utf-8"))
        if not _alive(int(data["pid"])):
            return None
        return Progress(str(data["kind"]), int(data["trial"]), int(data["trials"]),
                        str(data["block"]))  # fmt: skip
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return pid > 0
