"""The protocol of the paper's experiments: which trials a participant does, in which order.

Practice trials first (every setting x target once, random order, not measured), then
every setting C0-C5 x target once in a new random order, from the participant's own
seeds (`SeedSequence([seed, index, 1])` for its trial order). Plug-in laws are one more
setting each (`law_settings`). The runner is `app.lab.experiment`.
"""

from __future__ import annotations

from collections.abc import Sequence


def device_unavailable(name: str) -> str | None:
    """Why experiment `name` cannot run here (its device is missing), or None."""
    from scenes.presets import get_experiment
    from scenes.world import make_device

    exp = get_experiment(name)
    try:
        make_device(exp.device, exp.T)
    except (ImportError, AttributeError) as exc:
        return f"device {exp.device} is not available ({exc})"
    return None


def trial_plan(
    name: str, seed: int, index: int, practice: bool = True, laws: Sequence[str] = ()
) -> list[tuple]:
    """(block, setting, target) of participant `index`: practice, then measured trials
    (every setting of the paper's comparisons, then each plug-in law in `laws`)."""
    from scenes.presets import COMPARISONS

    settings = sorted({s for pair in COMPARISONS for s in pair}) + list(laws)
    blocks = ("practice", "main") if practice else ("main",)
    return shuffled_plan(name, settings, seed, index, 1, blocks)


def shuffled_plan(
    name: str,
    settings: Sequence[str],
    seed: int,
    index: int,
    stream: int,
    blocks: Sequence[str] = ("main",),
) -> list[tuple]:
    """(block, setting, target) for every setting x target of experiment `name` once per
    block, each block in its own random order from `SeedSequence([seed, index, stream])`."""
    import numpy as np

    from scenes.presets import get_experiment

    exp = get_experiment(name)
    targets = range(len(exp.geometry.targets)) if exp.task == "positioning" else (None,)
    combos = [(s, t) for s in settings for t in targets]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(index), stream]))
    plan = []
    for block in blocks:
        plan += [(block, *combos[i]) for i in rng.permutation(len(combos))]
    return plan


def law_settings(name: str, laws: Sequence[str] = ()) -> dict | None:
    """Experiment `name`'s table plus one setting per law in `laws` (C2's values for the
    parameters of the same name); None when there are no laws (the table as it is)."""
    from scenes.presets import get_experiment

    if not laws:
        return None
    table = dict(get_experiment(name).settings)
    for law in laws:
        table[law] = table["C2"].with_(controller=law, name=law)
    return table
