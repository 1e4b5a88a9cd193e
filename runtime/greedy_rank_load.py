"""Which robots the constructive planner's rules should spare: static work shares per robot.

Every atomic process names the hardware it needs, so each has a set of
capable robots. A robot's share is the fixed work of the processes it can do
that not every robot can, each split evenly over its capable robots (AMIGO,
the one arm robot of the default party, owns all picking; in a 4x12 party
two arm robots share it). The balancing rules (runtime.greedy_rank_blend)
charge a step a share of its time when a less loaded robot could do it, and
count a robot's forced idle time more the larger its share, so the robot
with the most unavoidable work starts that work first and leaves orders and
searches to the others.
"""

from __future__ import annotations

from dataclasses import dataclass

from compiler import model as m
from runtime.memo import per_model


@dataclass(frozen=True)
class Loads:
    """Per model: the capable robots of each atomic process and each robot's share of scarce work."""

    capable: dict[str, frozenset[str]]  # process URI -> robots with all its hardware
    share: dict[str, float]  # robot URI -> ticks of scarce work it would do on an even split

    def weight(self, robot: str) -> float:
        """The robot's share over the largest share (1.0 for the busiest robot, 0.0 without scarce work)."""
        top = max(self.share.values(), default=0.0)
        return self.share.get(robot, 0.0) / top if top else 0.0

    def spared(self, robot: str | None, process: str) -> bool:
        """Whether a robot with a smaller share could do the process (so `robot` should not)."""
        if robot is None:
            return False
        mine = self.share.get(robot, 0.0)
        return any(self.share.get(r, 0.0) < mine for r in self.capable.get(process, ()) if r != robot)


def _capable(model: m.ProcessModel, proc: m.AtomicProcess) -> frozenset[str]:
    if proc.agent is None:
        return frozenset()
    robots = model.world.robots.values()
    return frozenset(r.uri for r in robots if all(r.has_capability(c) for c in proc.requires))


def loads(model: m.ProcessModel) -> Loads:
    """The capable robots of each atomic process and the robots' shares of scarce work."""
    capable = {p.uri: _capable(model, p) for p in model.atomic}
    everyone = len(model.world.robots)
    share = dict.fromkeys(model.world.robots, 0.0)
    for p in model.atomic:
        robots = capable[p.uri]
        if 0 < len(robots) < everyone:
            for r in robots:
                share[r] += p.duration.ticks / len(robots)
    return Loads(capable, share)


loads_of = per_model(loads)  # the rules ask at every step
