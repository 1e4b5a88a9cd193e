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
  with `free`, only while the step's robot is still open: once a part has
  bound its robot (the robot that found a guest must ask the order), no
  other robot may do the step, and charging it only pushes the scarce robot
  to open further parts first, leaving its orders open (the 4x12 party);
- opening: a share of the step's time if it begins a part nothing of which
  has run (a robot that asks the guest it found before finding the next one
  gets the order out sooner);
- tail: subtracted, the work that must follow the step in sequence
  (runtime.greedy_rank_tail): long chains first, as list scheduling by
  critical path does;
- travel: the step's drive beyond the shortest drive any robot offered for
  the same Perform needs (runtime.greedy_rank.Look.excess): a robot that is
  free now but far away should leave the step to a nearer one that is free
  a little later (on big maps half the busy time is driving).
The weights in runtime.greedy_rank were measured on the default party, the
generated 2x4 and 4x12 parties and the hospital. Seeded rank noise (GRASP:
0.2-0.5 of the step's time, four seeds) never beat these deterministic blends
there, so no rule uses it.
"""

from __future__ import annotations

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
    opening: float = 0.0  # times the step's ticks, when it begins a part nothing of which has run
    tail: float = 0.0  # subtracted: long tails first (runtime.greedy_rank_tail)
    free: bool = False  # spare only steps whose robot the part has not fixed yet
    travel: float = 0.0  # times the ticks the step drives beyond the nearest robot's drive

    def __call__(self, o: Option, look: Look) -> float:
        key = o.step.end + look.wait(o) + self.follow * look.statics.follow.get(o.waiting.perform.uri, 0)
        if self.idle or self.idle_scarce:
            key += self.idle * look.idle(o) + self.idle_scarce * look.idle(o, scarce=True)
        if self.spare:
            key += self.spare * look.spare(o, free_only=self.free)
        if self.opening and look.fresh(o):
            key += self.opening * o.step.duration
        if self.tail:
            key -= self.tail * look.tails.get(o.waiting.perform.uri, 0)
        if self.travel:
            key += self.travel * look.excess(o)
        return key
