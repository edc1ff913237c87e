"""What the grip feels of the handle during a fine correction (docs/person.md, "The last millimetre").

Through the arm's long-latency feedback the person feels the handle's position tau_p
late (`ParticipantParams.proprioceptive_delay`, 50-100 ms: Pruszynski & Scott 2012;
the grip's response to a slip, 74 +- 9 ms, lies within: Johansson & Westling 1987),
and motions below `MOTION_THRESHOLD` go unfelt. Given a correction's intended
displacement of the handle (`push`), the handle felt as it began (`felt0`) and the
handle felt now (`felt`), all in m:

- `slipped`: the handle went on past the planned displacement by more than the
  threshold (a stick-slip jump, or a handle pulled away): the person lets go;
- `stuck`: a push whose motion would be felt has not moved it by the threshold: the
  person pushes on at once, without waiting for the picture (while the dot seen is
  still off the target on the push's side);
- `moved`: it was felt to move at all: the next correction aims from the handle felt.
"""

from __future__ import annotations

import math

# The smallest motion of the hand that the arm feels, m: 0.13 deg at the elbow with
# the muscles active (Taylor & McCloskey 1992, the mean; all subjects <= 0.3 deg)
# on the forearm's 0.34 m (Selen, Franklin & Wolpert 2009, Table 1).
MOTION_THRESHOLD = 0.34 * math.radians(0.13)

Vec2 = tuple[float, float]


def progress(push: Vec2, felt0: Vec2, felt: Vec2) -> float:
    """How far the handle felt has gone along `push` since `felt0`, m (0 for no push)."""
    a = math.hypot(*push)
    if a == 0.0:
        return 0.0
    return ((felt[0] - felt0[0]) * push[0] + (felt[1] - felt0[1]) * push[1]) / a


def slipped(push: Vec2, felt0: Vec2, felt: Vec2) -> bool:
    """The handle felt past the planned displacement (by more than the threshold)."""
    a = math.hypot(*push)
    return a > 0.0 and progress(push, felt0, felt) > a + MOTION_THRESHOLD


def stuck(push: Vec2, felt0: Vec2, felt: Vec2) -> bool:
    """A push big enough to be felt, and the handle felt not to have gone along it."""
    return math.hypot(*push) >= MOTION_THRESHOLD and progress(push, felt0, felt) < MOTION_THRESHOLD


def moved(felt0: Vec2, felt: Vec2) -> bool:
    """The handle felt to move (by at least the threshold, any way)."""
    return math.hypot(felt[0] - felt0[0], felt[1] - felt0[1]) >= MOTION_THRESHOLD
