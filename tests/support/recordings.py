"""Recordings for the tests: synthetic samples, and .rrd files read back with rerun's reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from app.telemetry.schema import TIMELINE
from scenes.sample import FIELDS, Sample

T = 1.0 / 1600.0


SETTINGS = {
    "device": "A",
    "controller": "tl_psmc",
    "K": 60000.0,
    "B": 210.0,
    "H": 0.1,
    "F_tau": 7.0,
    "T": T,
    "scene": "free",
    "setting": "C2",
}


def synthetic(n: int, *, tau: bool = True, t0: float = 0.0, seed: int = 0) -> list[Sample]:
    """Varied, non-round values: sines of different frequencies and phases plus noise."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    t = t0 + k * T
    cols = [t]
    for i in range(14):
        f, phase, amp = 0.3 + 0.37 * i, rng.uniform(0, 2 * np.pi), 10.0 ** rng.uniform(-5, 0)
        cols.append(amp * np.sin(2 * np.pi * f * t + phase) + rng.normal(0, amp * 1e-3, n))
    cols.append((np.sin(2 * np.pi * 0.7 * t) > 0.6).astype(float))
    a = np.column_stack(cols)
    if not tau:
        a[:, FIELDS.index("tau1")] = a[:, FIELDS.index("tau2")] = np.nan
    return [Sample(*row) for row in a.tolist()]


def read_back(path: Path) -> dict[str, list[dict]]:
    """entity path (no leading /) -> its rows as dicts (RowId dropped; `_static`;
    `_ns` = the sim_time in integer ns, read as int64 from the arrow column)."""
    rows: dict[str, list[dict]] = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if n != "rerun.controls.RowId"]
        entity = chunk.entity_path.lstrip("/")
        if TIMELINE in batch.schema.names:
            ns = batch.column(TIMELINE).to_numpy().astype("timedelta64[ns]").astype(np.int64)
        else:
            ns = [None] * batch.num_rows
        for row, t_ns in zip(batch.select(names).to_pylist(), ns, strict=True):
            row["_static"] = chunk.is_static
            row["_ns"] = None if t_ns is None else int(t_ns)
            rows.setdefault(entity, []).append(row)
    return rows


def series(rows: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(ns, values) of an entity's temporal Scalars rows, sorted by time."""
    data = [r for r in rows if not r["_static"] and r.get("Scalars:scalars") is not None]
    data.sort(key=lambda r: r["_ns"])
    ns = np.array([r["_ns"] for r in data], dtype=np.int64)
    values = np.array([r["Scalars:scalars"] for r in data], dtype=np.float64)
    return ns, values


def duration_type(path: Path, entity: str) -> str:
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path == f"/{entity}" and not chunk.is_static:
            return str(chunk.to_record_batch().schema.field(TIMELINE).type)
    raise AssertionError(f"{entity} not found")
