"""Which of a node's candidate steps the constructive planner ranks: live ones, a few per Perform and robot.

A big party offers a PickUp per ordered guest, arm robot and storage place;
ranking them all at every step cost most of a step. Options are grouped by
configuration, Perform and robot, and of each group only a few live ones (not
doomed, runtime.greedy_deadends) go on to the priority rules (runtime.greedy_rank):
- the KEEP earliest by end and the KEEP earliest by start (the rules order a
  group by one of these; nothing else they look at differs within a group);
- for a positioning Perform (a robot driving where a partner must meet it) the
  order is by when both can be there: the later of its end and its partner's
  earliest end at the same place, as the rules' wait counts it;
- at most TWINS with the same start and end (alike for the rules; a few are
  enough to backtrack over).
"""

from __future__ import annotations

from dataclasses import dataclass

from compiler import model as m
from runtime.greedy_deadends import DeadEnds
from runtime.greedy_static import Statics
from runtime.greedy_steps import Option
from runtime.timeline import Timeline

TWINS = 2  # options kept per Perform, robot, start and end
KEEP = 2  # live options kept per Perform and robot, by each order
Env = dict[m.Var, m.Const]
NEVER = 1 << 60  # the meeting time when the partner cannot reach the place now
# (configuration, place term) -> place -> Perform -> earliest end there
Meets = dict[tuple[int, m.Var], dict[m.Const, dict[str, int]]]



def values(option: Option) -> dict[m.Var, m.Const]:
    """The values the option's step gives its Perform's variables."""
    args = dict(option.step.args)
    return {t: args[u] for u, t in option.waiting.perform.args if isinstance(t, m.Var) and u in args}


@dataclass
class Sifter:
    """Sifts one node's options (see the module docstring)."""

    model: m.ProcessModel
    deadends: DeadEnds
    statics: Statics

    def sift(self, found: list[Option], timeline: Timeline) -> list[Option]:
        """The options kept, in their given order."""
        self.deadends.forget()
        groups: dict[tuple[int, int, str | None], list[Option]] = {}
        for o in found:
            groups.setdefault((id(o.config), id(o.waiting), o.step.robot), []).append(o)
        meets = self._meets(found)
        outlooks: dict[int, tuple[dict, Env]] = {}
        kept: set[int] = set()
        for group in groups.values():
            kept |= self._live(group, timeline, outlooks, meets)
        return [o for o in found if id(o) in kept]

    def _place(self, o: Option) -> tuple[m.Var, m.Const] | None:
        """The open term a positioning option drives to and the place it gives it, if any."""
        if o.waiting.perform.uri not in self.statics.positioning:
            return None
        proc = self.model.processes[o.step.process]
        term = m.drive_target(proc, o.waiting.perform.args)
        value = m.drive_target(proc, o.step.args) if isinstance(term, m.Var) else None
        return (term, value) if value is not None else None  # type: ignore[return-value]

    def _meets(self, found: list[Option]) -> Meets:
        """Per configuration and place term: each positioning Perform's earliest end at each place."""
        out: Meets = {}
        for o in found:
            place = self._place(o)
            if place is not None:
                ends = out.setdefault((id(o.config), place[0]), {}).setdefault(place[1], {})
                uri = o.waiting.perform.uri
                ends[uri] = min(ends.get(uri, NEVER), o.step.end)
        return out

    def _meet(self, o: Option, meets: Meets) -> int:
        """When the option's robot and its partners can all be at its place (its end without partners)."""
        place = self._place(o)
        if place is None:
            return o.step.end
        by_place, uri = meets.get((id(o.config), place[0]), {}), o.waiting.perform.uri
        if not any(u != uri for ends in by_place.values() for u in ends):
            return o.step.end
        partner = min((e for u, e in by_place.get(place[1], {}).items() if u != uri), default=NEVER)
        return max(o.step.end, partner)

    def _live(self, group: list[Option], timeline: Timeline, outlooks: dict[int, tuple[dict, Env]],
              meets: Meets) -> set[int]:
        """The ids of the options kept of one Perform's options for one robot."""
        first = group[0]
        if id(first.config) not in outlooks:
            env = dict(first.config[1])
            outlooks[id(first.config)] = (self.deadends.outlook(first.config[0], env), env)
        outlook, verdicts, kept = outlooks[id(first.config)], {}, set()
        meet = {id(o): self._meet(o, meets) for o in group}
        name = {id(o): tuple(str(v.value) for _, v in o.step.args) for o in group}  # a tie-break
        orders = (lambda o: (meet[id(o)], o.step.end, o.step.start, name[id(o)]),
                  lambda o: (o.step.start, meet[id(o)], o.step.end, name[id(o)]))
        for order in orders:
            timings: dict[tuple[int, int], int] = {}
            live = 0
            for o in sorted(group, key=order):
                timing = (o.step.start, o.step.end)
                if live >= KEEP:
                    break
                if timings.get(timing, 0) < TWINS and not self._doomed(o, timeline, outlook, verdicts):
                    timings[timing] = timings.get(timing, 0) + 1
                    live += 1
                    kept.add(id(o))
        return kept

    def _doomed(self, o: Option, timeline: Timeline, outlook: tuple[dict, Env],
                verdicts: dict[int, bool]) -> bool:
        """runtime.greedy_deadends' doom test of the option (once per option); `outlook` with its env."""
        if id(o) not in verdicts:
            now = [timeline.state_at(o.step.start)]
            verdicts[id(o)] = self.deadends.doomed(outlook[0], outlook[1], o.entered, values(o), now)
        return verdicts[id(o)]
