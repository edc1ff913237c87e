"""Who drives a world for the page, and the one place that hands it over.

A world has at most one page `Driver` at a time: the autopilot, a Compare H or a
Take part run (app/realtime/autopilot.py, compare.py, protocol.py). They never set
`world.driver` themselves:

- `take(world, make, note)` makes the driver `make(world)` the world's: whichever
  driver held it is ended first (`stop`), so the new one is made on the person's own
  arm and setting, the ones it restores.
- `stop(world, note)` ends the driver that holds the world (Stop, a drag, another
  choice on the page): the driver is told (`Driver.stopped`: a trial it ran is
  aborted, its view says why), then `release` restores.
- `release(world, driver)` is the restore, in one place: the driver lets go of the
  world, the hand lets go of the tool and gets the person's own arm back if the
  driver held the grip, and the setting it took over comes back.

A driver that finishes by itself (the last trial of a comparison or a run) calls
`release`. All of these are session commands: they run on the thread that steps
the world. The person's own arm while a driver grips with another is `own_arm`;
`set_own_arm` and `carry_arm` keep it across the driver and a new world.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Literal, Protocol, TypeVar, runtime_checkable

if TYPE_CHECKING:
    from scenes.arm import ArmParams
    from scenes.setting import Setting
    from scenes.world import World

D = TypeVar("D", bound="Driver")


@runtime_checkable
class Driver(Protocol):
    """What drives a world for the page, sample by sample (the autopilot, Compare H,
    Take part).

    `driver(world)` runs before each sample. `hand_params`: the person's own arm
    while the driver holds the grip with another (restored when it lets go), or
    None if it does not hold it. `setting_before`: the setting it took over (restored
    when it lets go), or None if it leaves the setting to the page. `stopped(world,
    note)`: it is being ended from outside (before `release` restores). A world's
    other drivers (a scripted hand, a bare virtual participant) are plain callables:
    the person's arm is then the hand's.
    """

    hand_params: ArmParams | None
    setting_before: Setting | None

    def __call__(self, world: World) -> None: ...

    def stopped(self, world: World, note: str) -> None: ...


def holder(world) -> Driver | None:
    """The page driver that drives `world`, if any (no Protocol check for None: it costs
    tens of microseconds, and every page refresh asks)."""
    driver = world.driver
    return driver if driver is not None and isinstance(driver, Driver) else None


def take(world, make: Callable[[World], D], note: str) -> D:
    """Make the driver `make(world)` drive `world` (a session command); whichever
    driver held it is ended first with `note` (`stop`). Returns the new driver."""
    stop(world, note)
    driver = world.driver = make(world)
    return driver


def stop(
    world, note: str = "", *, holding: Literal["grip", "setting"] | None = None
) -> Driver | None:
    """End the driver of `world` (a session command): it is told why (`note`), then
    `release` restores. holding "grip": only a driver that holds the grip (a drag
    takes it: a person's own Take part run goes on); "setting": only one that holds
    the setting (a choice on the page: the autopilot stays on). Returns the driver
    ended, or None."""
    driver = holder(world)
    if driver is None:
        return None
    if holding == "grip" and driver.hand_params is None:
        return None
    if holding == "setting" and driver.setting_before is None:
        return None
    driver.stopped(world, note)
    release(world, driver)
    return driver


def release(world, driver: Driver) -> None:
    """`driver` lets go of `world`: no driver; if it held the grip, the hand lets go
    and the person's own arm comes back; the setting it took over comes back."""
    if world.driver is driver:
        world.driver = None
    if driver.hand_params is not None:
        world.hand.release()
        world.hand.params = driver.hand_params
    if driver.setting_before is not None:
        world.set_setting(driver.setting_before)


# ----------------------------------------------------------------- the person's arm


def gripping(world) -> Driver | None:
    """The `Driver` that holds `world`'s grip with an arm of its own, if any."""
    driver = holder(world)
    return driver if driver is not None and driver.hand_params is not None else None


def own_arm(world) -> ArmParams:
    """The person's own arm: the hand's, or, while a driver holds the grip with its
    participant's arm, the one that driver restores."""
    driver = gripping(world)
    return driver.hand_params if driver is not None else world.hand.params


def set_own_arm(world, params: ArmParams) -> None:
    """Make `params` the person's own arm (a session command): the hand's now, or, while
    a driver holds the grip, the one it restores when it lets go."""
    driver = gripping(world)
    if driver is not None:
        driver.hand_params = params
    else:
        world.hand.params = params


def carry_arm(old, new) -> None:
    """`new` replaces `old`: the person's own arm goes along, with the grip of `new`'s
    device if that changed (device A's handle is gripped harder); an arm left at the
    old device's page default becomes the new device's default. Call before
    `autopilot.carry_over`, which keeps the arm as the one to restore."""
    from dataclasses import replace

    from scenes.arm import GRIPS, PAGE_ARMS, arm_preset

    arm = own_arm(old)
    a, b = old.device.name, new.device.name
    if b != a:
        ff = arm.feedforward
        if arm == arm_preset(PAGE_ARMS[a], a, feedforward=ff, smoothing=arm.smoothing):
            arm = arm_preset(PAGE_ARMS[b], b, feedforward=ff, smoothing=arm.smoothing)
        else:
            arm = replace(arm, **GRIPS[b])
    new.hand.params = arm
