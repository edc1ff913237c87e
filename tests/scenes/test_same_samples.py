"""Behaviour unchanged by the table of laws: 2000-step runs hash as on main.

The hashes were recorded with main's code (commit a8d5e7a, before the table)
for every built-in law on both devices: each experiment's settings C0-C5 and
PD, psmc and pd on its device, and a switch mid-run (C2 -> pd, C2 -> C0). A
changed hash means changed samples; re-record only for an intended change
(or a new pymunk / pinocchio / numpy whose arithmetic differs).
"""

from __future__ import annotations

import hashlib

import pytest

from scenes.presets import SETTING_NAMES, get_setting
from scenes.sample import samples_to_array
from scenes.scripted import ScriptedHand
from scenes.world import make_world

RECORDED = {
    "I/C0": "282f3e27e9d51351",
    "I/C1": "8fa6bfb002bef40f",
    "I/C2": "38b9677afd00a8ac",
    "I/C2->C0": "789dc47882c87dfe",
    "I/C2->pd": "922a3d15daf2f1f9",
    "I/C3": "e8995a89e628f4df",
    "I/C4": "92704c1e693ed46f",
    "I/C5": "344c83f5673a1420",
    "I/PD": "bcd178f37b042b01",
    "I/pd": "0ef887bcd71670f0",
    "I/psmc": "01d5154412923a33",
    "II/C0": "a71c4d09ba4e4366",
    "II/C1": "5dce6f74c4f9ef94",
    "II/C2": "e3bc34d92483038b",
    "II/C2->C0": "897fe29a736cc86f",
    "II/C2->pd": "0a95f38366592217",
    "II/C3": "b92547663d663613",
    "II/C4": "107dc369565b3159",
    "II/C5": "ba03429dba7a023e",
    "II/PD": "90a428bd6a320d90",
    "II/pd": "5bbcb5936310270b",
    "II/psmc": "de976de83267e36e",
    "III/C0": "3d0e655b0d090216",
    "III/C1": "4810955abe506690",
    "III/C2": "38fcf7908d91d60b",
    "III/C2->C0": "5bec9b962ad0123b",
    "III/C2->pd": "21ffd8cbd268b1b3",
    "III/C3": "a275408b5a23ee2b",
    "III/C4": "54a723c46cd5d40c",
    "III/C5": "15684a64481e1443",
    "III/PD": "e66d1bffc0d868bd",
    "III/pd": "3f5440a8df9e60fc",
    "III/psmc": "f8939d7943aa565c",
    "IV/C0": "8f4948c4f942382c",
    "IV/C1": "09cbce356649151c",
    "IV/C2": "957fd90de2ae3000",
    "IV/C2->C0": "9d38bf892414a40a",
    "IV/C2->pd": "7275417848536165",
    "IV/C3": "006697e1f23a35e9",
    "IV/C4": "62572330a967c91e",
    "IV/C5": "347f01eec516c7f0",
    "IV/PD": "65ef7b3513cded5f",
    "IV/pd": "4352f7ba8bdcb047",
    "IV/psmc": "84b06574f96468ca",
}


def _cases():
    for exp in ("I", "II", "III", "IV"):
        dev = "A" if exp in ("I", "II") else "B"
        base = get_setting(dev, "C2", exp)
        yield from ((f"{exp}/{n}", exp, n, None) for n in SETTING_NAMES)
        yield f"{exp}/psmc", exp, base.with_(controller="psmc", F=3.0), None
        yield f"{exp}/pd", exp, base.with_(controller="pd", F=3.0), None
        yield f"{exp}/C2->pd", exp, "C2", base.with_(controller="pd", F=2.0)
        yield f"{exp}/C2->C0", exp, "C2", get_setting(dev, "C0", exp)


def _hash(exp, setting, switch, n=2000):
    w = make_world(exp, setting, seed=3, driver=ScriptedHand())
    w.start_trial(countdown=0.1)
    s = w.run(n // 2)
    if switch is not None:
        w.set_setting(switch)
    s += w.run(n - n // 2)
    return hashlib.sha256(samples_to_array(s).tobytes()).hexdigest()[:16]


@pytest.mark.parametrize(
    ("key", "exp", "setting", "switch"), [pytest.param(*c, id=c[0]) for c in _cases()]
)
def test_same_seed_same_samples_as_before_the_table(key, exp, setting, switch):
    if exp in ("I", "II"):
        pytest.importorskip("scenes.fivebar")
    assert _hash(exp, setting, switch) == RECORDED[key]


def test_every_recorded_case_is_run():
    assert sorted(k for k, *_ in _cases()) == sorted(RECORDED)
