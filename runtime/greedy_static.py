"""What the constructive planner's priority rules know about the model before searching.

- Split-Join parents: which Performs are branches of one Split-Join (their
  later partners wait for all of them);
- positioning Performs: those that drive a robot to where a later step of the
  same body needs it to stand (a tray robot coming to the bar to be loaded);
- follow-up load: the work a Perform leaves to its own robot later in the same
  body (a PickUp that starts ServeByArm leaves a HandOver drive to the arm
  robot; the same PickUp starting ServeByTray leaves only PlaceOnTray).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT
from runtime.greedy_deadends import perform_atoms


@dataclass(frozen=True)
class Statics:
    """Static facts of one model for the rules (runtime.greedy_rank)."""

    parent: dict[str, str]  # Perform URI -> URI of the Split-Join it is a direct child of
    positioning: frozenset[str]  # Performs that drive a robot where a later step needs it
    follow: dict[str, int]  # Perform URI -> ticks its robot still owes the same body afterwards
    exclusive: dict[str, int]  # robot URI -> how many atomic processes no other robot can do

    def join_of(self, uri: str) -> str | None:
        """The Split-Join the construct is a direct child of, if any."""
        return self.parent.get(uri)


def _agent_and_target(model: m.ProcessModel, p: m.Perform) -> tuple[m.Term | None, m.Term | None]:
    """The acting robot's term and, for a travelling Perform, the target's term."""
    proc = model.processes.get(p.process)
    if not isinstance(proc, m.AtomicProcess) or proc.agent is None:
        return None, None
    return dict(p.args).get(proc.agent), m.drive_target(proc, p.args)


def _atomic_performs(model: m.ProcessModel, body: m.Construct) -> list[m.Perform]:
    return [c for c in m.walk(body) if isinstance(c, m.Perform)
            and isinstance(model.processes.get(c.process), m.AtomicProcess)]


def _positioning(model: m.ProcessModel, performs: list[m.Perform]) -> set[str]:
    """Performs driving a robot to a place another Perform of the body needs it at."""
    needs = [(p.uri, a.args) for p in performs
             for a in perform_atoms(model.processes[p.process], p, {}) if a.predicate == AT]  # type: ignore
    out = set()
    for p in performs:
        robot, target = _agent_and_target(model, p)
        if target is not None and any(args == (robot, target) and uri != p.uri for uri, args in needs):
            out.add(p.uri)
    return out


def mean_travel(model: m.ProcessModel) -> int:
    """The average drive between two locations over robots: a follow-up drive's guess."""
    world = model.world
    pairs = list(itertools.combinations(sorted(world.locations), 2))[:200]
    robots = sorted(world.robots)[:8]
    ticks = [world.travel_ticks(r, a, b) for r in robots for a, b in pairs
             if world.locations[a].coords and world.locations[b].coords]
    return sum(ticks) // len(ticks) if ticks else 0


def _follow(model: m.ProcessModel, performs: list[m.Perform], drive: int) -> dict[str, int]:
    """Per Perform: fixed ticks (plus a guessed drive) of the body's other steps by the same robot."""
    out = {}
    for p in performs:
        robot, _ = _agent_and_target(model, p)
        owed = 0
        for q in performs:
            other, target = _agent_and_target(model, q)
            if q.uri != p.uri and robot is not None and other == robot:
                owed += model.processes[q.process].duration.ticks + (drive if target is not None else 0)  # type: ignore
        out[p.uri] = owed
    return out


def statics(model: m.ProcessModel) -> Statics:
    """The static facts of every composite body of the model."""
    parent: dict[str, str] = {}
    positioning: set[str] = set()
    follow: dict[str, int] = {}
    drive = mean_travel(model)
    for proc in model.composite:
        if proc.body is None:
            continue
        performs = _atomic_performs(model, proc.body)
        positioning |= _positioning(model, performs)
        follow.update(_follow(model, performs, drive))
        for c in m.walk(proc.body):
            if isinstance(c, m.SplitJoin):
                parent.update({child.uri: c.uri for child in c.children})
    return Statics(parent, frozenset(positioning), follow, exclusive_work(model))


def capable(model: m.ProcessModel, proc: m.AtomicProcess) -> list[str]:
    """The robots with every hardware class the process requires."""
    return [r.uri for r in model.world.robots.values() if all(r.has_capability(c) for c in proc.requires)]


def exclusive_work(model: m.ProcessModel) -> dict[str, int]:
    """Per robot: the atomic processes only it can do (AMIGO, the one arm robot, has four)."""
    out = dict.fromkeys(model.world.robots, 0)
    for proc in model.atomic:
        robots = capable(model, proc) if proc.agent is not None else []
        if len(robots) == 1:
            out[robots[0]] += 1
    return out
