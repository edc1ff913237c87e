"""Open a recorded session with the teaching layout (`haptic-guide review`, `app.cli.review`).

A native rerun viewer when a display exists (DISPLAY / WAYLAND_DISPLAY), else
rerun's web viewer (from the installed wheel) on 127.0.0.1, with its address
printed. The layout is `app.telemetry.blueprint.make_blueprint(live=False)`, written to a
temporary `.rbl` for the recording's application id and loaded next to it.
"""

from __future__ import annotations

import tempfile
import urllib.parse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # rerun is imported when reviewing, not when the CLI parses arguments
    import rerun as rr

    from app.telemetry.viewer import ViewerProcess

EXIT_BAD_INPUT = 2  # exit code for a missing or unreadable recording


class ReviewError(Exception):
    """The path is not a readable rerun recording (one-line, user-facing message)."""


def check_recording(path: str | Path) -> tuple[list[str], bool]:
    """Application ids of the recordings in the file, and whether it holds joint torques.

    Raises ReviewError with a one-line message for a missing path, a directory,
    a file that is not a rerun recording, or one without any recording in it.
    """
    import rerun as rr

    p = Path(path)
    if not p.exists():
        raise ReviewError(f"{p}: no such file")
    if p.is_dir():
        raise ReviewError(f"{p}: is a directory, expected a .rrd file")
    try:
        reader = rr.chunk.RrdReader(p)
        stores = reader.recordings()
    except (RuntimeError, ValueError, OSError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        reason = reason.split(f"{p}: ", 1)[-1]  # rerun repeats the path
        raise ReviewError(f"{p}: not a readable rerun recording ({reason})") from None
    if not stores:
        raise ReviewError(f"{p}: the file holds no rerun recording")
    app_ids = sorted({s.application_id for s in stores})
    return app_ids, _has_tau(reader)


def _has_tau(reader: rr.chunk.RrdReader) -> bool:
    from app.telemetry.schema import TAU

    try:
        return f"/{TAU}" in set(reader.store().schema().entity_paths())
    except Exception:  # noqa: BLE001 - files without a footer: show the torque plot anyway
        return True


def write_blueprints(app_ids: list[str], has_tau: bool, folder: Path) -> list[Path]:
    """The review layout as one `.rbl` per application id, in folder."""
    from app.telemetry.blueprint import make_blueprint

    paths = []
    for i, app_id in enumerate(app_ids):
        path = folder / f"layout_{i}.rbl"
        make_blueprint(has_tau=has_tau, live=False).save(app_id, str(path))
        paths.append(path)
    return paths


def start_review(
    path: str | Path, *, web: bool | None = None, web_port: int = 0, quiet: bool = False
) -> tuple[ViewerProcess, str | None, tempfile.TemporaryDirectory]:
    """Check the recording and start a viewer on it with the review layout.

    web: None picks the native viewer when a display exists, else the web viewer.
    Returns (viewer process, web address or None, the temporary folder holding
    the layout; keep it until the viewer has read it). Raises ReviewError.
    """
    from app.telemetry.viewer import ViewerProcess, free_port, has_display, start_web_viewer

    app_ids, has_tau = check_recording(path)
    tmp = tempfile.TemporaryDirectory(prefix="haptic-guide-review-")
    files = [
        str(Path(path).resolve()),
        *map(str, write_blueprints(app_ids, has_tau, Path(tmp.name))),
    ]
    if web is None:
        web = not has_display()
    if not web:
        return ViewerProcess(["--bind", "127.0.0.1", *files], quiet=quiet), None, tmp
    grpc_port = free_port()
    viewer = start_web_viewer(web_port=web_port, grpc_port=grpc_port, extra=files, quiet=quiet)
    grpc = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    return viewer, f"{viewer.url}/?url={grpc}", tmp
