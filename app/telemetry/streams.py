"""The sinks of one `Telemetry`: a private RecordingStream per sink, opened together.

A live gRPC server on `host` (a viewer connects to its `grpc_uri`) and/or a
`.rrd` file, as two RecordingStreams of one recording id; each `Stream` keeps
its own batch size and decimation. Never rerun's global stream: several
sessions share a server process.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import rerun as rr

from app.telemetry.plots import Plots
from app.telemetry.viewer import free_port, url_host


class Stream:
    """One RecordingStream with its own batch size and decimation state."""

    def __init__(self, rec: rr.RecordingStream, batch_rows: int, every: int = 1) -> None:
        self.rec = rec
        self.batch_rows = batch_rows
        self.every = every  # keep every n-th sample (1: all of them)
        self.phase = 0  # samples queued, mod every
        self.pending: list[np.ndarray] = []
        self.n_pending = 0
        self.plots = Plots(rec, every)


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
        streams.append(Stream(recording(application_id, recording_id, sink), flush_rows))
        grpc_uri = f"rerun+http://{url_host(host)}:{port}/proxy"
    if record is not None:
        path = Path(record)
        path.parent.mkdir(parents=True, exist_ok=True)
        sink = rr.FileSink(str(path), write_footer=write_footer)
        streams.append(
            Stream(recording(application_id, recording_id, sink), file_flush_rows, file_every)
        )
    return streams, grpc_uri
