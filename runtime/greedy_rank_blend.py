"""Weighted sums of a candidate step's costs: the main key of the balancing priority rules.

A rule that sorts by one feature after another lets the first feature decide
almost every step; the parties need several costs traded against each other:
- end: when the step ends (plus the just-in-time wait of a step that only
  positions its robot for a Split-Join partner, runtime.greedy_rank.Look.wait);
- idle: the ticks other robots lose when the step raises the start floor
  (steps are placed in nondecreasing start order, so a robot whose next step
  could start earlier can never use that gap); `idle_scarce` counts each
  robot's loss again in proportion to its share of scarce work
  (runtime.greedy_rank_load): an idle arm robot delays the whole party;
- follow: the work the step's robot owes the same body (runtime.greedy_static;
  it picks ServeByTray's reading of a PickUp over ServeByArm's HandOver drive);
- spare: the step's time if a robot with less scarce work could do it;
- noise: a seeded pseudo-random share of the step's time (GRASP): passes with
  different seeds give different plans, and the cheapest wins.
The weights in runtime.greedy_rank were measured on the default party and the
generated 2x4 and 4x12 parties.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

from runtime.greedy_steps import Option

if TYPE_CHECKING:
    from runtime.greedy_rank import Look


@dataclass(frozen=True)
class Blend:
    """Weights of a step's costs; calling it gives the option's key (lower first)."""

    idle: float = 0.0
    idle_scarce: float = 0.0
    follow: float = 0.0
    spare: float = 0.0
    tail: float = 0.0  # subtracted: long tails first (runtime.greedy_rank_tail)
    noise: float = 0.0
    seed: int = 0

    def __call__(self, o: Option, look: Look) -> float:
        key = o.step.end + look.wait(o) + self.follow * look.statics.follow.get(o.waiting.perform.uri, 0)
        if self.idle or self.idle_scarce:
            key += self.idle * look.idle(o) + self.idle_scarce * look.idle(o, scarce=True)
        if self.spare:
            key += self.spare * look.spare(o)
        if self.tail:
            key -= self.tail * look.tails.get(o.waiting.perform.uri, 0)
        if self.noise:
            key += self.noise * o.step.duration * noise(self.seed, o)
        return key


def noise(seed: int, o: Option) -> float:
    """A pseudo-random number in [0, 1) per seed and step, the same in every run (no hash salt)."""
    text = f"{seed}|{o.step.process}|{o.step.robot}|{o.waiting.perform.uri}|{o.step.args!r}"
    return zlib.crc32(text.encode()) / 2**32
