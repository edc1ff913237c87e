"""The session's short history: the last seconds of samples, decimated, in a ring buffer.

`History(seconds, T)` keeps about `seconds` of sim time at `HISTORY_RATE` rows
per second (every n-th sample, n = round(1 / (HISTORY_RATE T)); the phase
carries over from one batch to the next), as float rows with the columns
`scenes.sample.FIELDS`. A new sample interval T starts it afresh. Not
thread-safe: the session holds its lock around every call.
"""

from __future__ import annotations

import numpy as np

from scenes.sample import FIELDS, Sample

HISTORY_RATE = 200.0  # rows per second of sim time in the history, Hz


class History:
    """The last `seconds` of samples at `HISTORY_RATE`, oldest first in `array()`."""

    def __init__(self, seconds: float, T: float) -> None:
        self.seconds = seconds
        self.reset(T)

    def reset(self, T: float) -> None:
        """Empty, for samples every T s."""
        self.T = T
        self._decim = max(1, round(1.0 / (HISTORY_RATE * T)))
        rows = max(2, int(self.seconds / (T * self._decim)))
        self._rows = np.full((rows, len(FIELDS)), np.nan)
        self._i = 0  # next row to write
        self._n = 0  # rows written, capped at len(rows)
        self._phase = 0  # samples seen, mod the decimation

    def append(self, samples: list[Sample], T: float) -> None:
        """Add a batch of samples taken every T s (a new T starts afresh)."""
        if T != self.T:
            self.reset(T)
        start = (-self._phase) % self._decim
        picked = samples[start :: self._decim]
        self._phase = (self._phase + len(samples)) % self._decim
        if not picked:
            return
        rows = np.asarray(picked, dtype=np.float64)
        size = len(self._rows)
        if len(rows) >= size:
            rows = rows[-size:]
        k = len(rows)
        i = self._i
        first = min(k, size - i)
        self._rows[i : i + first] = rows[:first]
        if k > first:
            self._rows[: k - first] = rows[first:]
        self._i = (i + k) % size
        self._n = min(size, self._n + k)

    def array(self) -> np.ndarray:
        """A copy of the rows kept, oldest first: (n, len(FIELDS))."""
        if self._n < len(self._rows):
            return self._rows[: self._n].copy()
        return np.concatenate((self._rows[self._i :], self._rows[: self._i]))
