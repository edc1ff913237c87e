"""The progress bar of long runs (experiment, sweep): tqdm on stderr."""

from __future__ import annotations

from collections.abc import Callable

from tqdm import tqdm

Progress = Callable[[int, int], None]  # tick(done, total)


def progress_bar(label: str, file=None) -> Progress:
    """A `tick(done, total)` that draws `label: 50%|#####     | 1/2 [...]` on stderr
    (or `file`); the bar opens at the first tick and closes when done reaches total."""
    bar: tqdm | None = None

    def tick(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc=label, file=file, dynamic_ncols=True, leave=True)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()

    return tick
