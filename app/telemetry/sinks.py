"""Opening a `Telemetry`: its sinks (a `.rrd` file, a gRPC server) and its viewer.

`open_telemetry` checks the options, opens one private RecordingStream per sink
(a live gRPC server on `host`, a viewer connects to its `grpc_uri`, and/or a
`.rrd` file, both of one recording id), starts the viewer the live mode asks
for and hands them to a `Telemetry`, which only buffers and sends. Never
rerun's global stream: several sessions share a server process.

The live sinks bind to 127.0.0.1 (or the host asked for).
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Literal

import rerun as rr

from app.telemetry.recorder import Telemetry, check_flush_interval
from app.telemetry.streams import Stream
from app.telemetry.viewer import free_port, open_viewer, url_host

APPLICATION_ID = "haptic-guide"
LiveMode = Literal["off", "grpc", "web", "spawn"]
LIVE_MODES: tuple[str, ...] = ("off", "grpc", "web", "spawn")

DEFAULT_SERVER_MEMORY_LIMIT = "64MiB"  # gRPC server's buffer for late viewers, oldest dropped
DEFAULT_FLUSH_ROWS = 200  # samples per send_columns batch: 125 ms at 1600 Hz, 200 ms at 1 kHz
FILE_FLUSH_ROWS = 1600  # without a live viewer: bigger chunks, smaller files (1 s at 1600 Hz)


def open_telemetry(
    *,
    record: str | os.PathLike[str] | None = None,
    live: LiveMode = "off",
    host: str = "127.0.0.1",
    grpc_port: int = 0,
    web_port: int = 0,
    server_memory_limit: str = DEFAULT_SERVER_MEMORY_LIMIT,
    flush_rows: int = DEFAULT_FLUSH_ROWS,
    file_flush_rows: int = FILE_FLUSH_ROWS,
    file_every: int = 1,
    write_footer: bool = True,
    application_id: str = APPLICATION_ID,
    recording_id: str | None = None,
    **options: object,
) -> Telemetry:
    """One session's telemetry, its sinks and viewer open.

    record: write everything to this `.rrd` (closed cleanly by `Telemetry.close`).
    live: "off"; "grpc" (a gRPC server on `host` that a viewer can connect to,
    `grpc_uri`); "web" (plus rerun's web viewer on `host`, `viewer_url`);
    "spawn" (plus a native viewer window where a display exists).
    server_memory_limit bounds what the gRPC server keeps for late viewers.
    The live stream sends in batches of `flush_rows` (default 200: 125 ms at
    1600 Hz), the file in batches of `file_flush_rows` (default 1600: fewer,
    bigger chunks make smaller files and a smaller footer in memory).
    file_every=n keeps every n-th sample in the file only (n = 2 halves it; the
    default 1 keeps every sample, exactly as the world made it).
    write_footer=False drops the file's manifest (rerun keeps ~2 KB per chunk in
    memory for it, ~2 MB per minute here) for very long recordings.
    Other keywords (settings, has_tau, plots, blueprint, flush_interval_s) go to
    `Telemetry`. ValueError, before anything is opened, for a wrong option.
    """
    _check_options(live, flush_rows=flush_rows, file_flush_rows=file_flush_rows,
                   file_every=file_every)  # fmt: skip
    check_flush_interval(options.get("flush_interval_s"))
    streams, grpc_uri = open_streams(
        record=record,
        live=live != "off",
        host=host,
        grpc_port=grpc_port,
        server_memory_limit=server_memory_limit,
        flush_rows=flush_rows,
        file_flush_rows=file_flush_rows,
        file_every=file_every,
        write_footer=write_footer,
        application_id=application_id,
        recording_id=recording_id or uuid.uuid4().hex,
    )
    viewer, viewer_url = open_viewer(live, grpc_uri, host=host, web_port=web_port)
    return Telemetry(streams, grpc_uri=grpc_uri, viewer=viewer, viewer_url=viewer_url, **options)


def _check_options(live: str, **counts: int) -> None:
    """ValueError unless live is a LIVE_MODE and each count an integer >= 1."""
    if live not in LIVE_MODES:
        raise ValueError(f"live must be one of {LIVE_MODES}, got {live!r}")
    for name, n in counts.items():
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {n!r}")


def recording(application_id: str, recording_id: str, sink: object) -> rr.RecordingStream:
    """A private RecordingStream (never rerun's global one) feeding one sink."""
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    rec.set_log_time_enabled(False)  # one timeline: sim_time
    rec.set_log_tick_enabled(False)
    rec.set_sinks(sink)
    return rec


def open_streams(
    *,
    record: str | os.PathLike[str] | None,
    live: bool,
    host: str,
    grpc_port: int,
    server_memory_limit: str,
    flush_rows: int,
    file_flush_rows: int,
    file_every: int,
    write_footer: bool,
    application_id: str,
    recording_id: str,
) -> tuple[list[Stream], str | None]:
    """The streams (live first, then the file) and the live server's `grpc_uri`."""
    streams: list[Stream] = []
    grpc_uri = None
    if live:
        port = grpc_port or free_port(host)
        sink = rr.GrpcServerSink(bind_ip=host, port=port, server_memory_limit=server_memory_limit)
        streams.append(Stream(recording(application_id, recording_id, sink), flush_rows, live=True))
        grpc_uri = f"rerun+http://{url_host(host)}:{port}/proxy"
    if record is not None:
        path = Path(record)
        path.parent.mkdir(parents=True, exist_ok=True)
        sink = rr.FileSink(str(path), write_footer=write_footer)
        streams.append(
            Stream(recording(application_id, recording_id, sink), file_flush_rows, file_every)
        )
    return streams, grpc_uri
