"""Exchange what two runs of one composite do: a structured kick for local search.

Moves rebind a variable only where the first step that uses it can follow
(another can at the same storage), so the objects a run chose when it was
first built stay its own: on a party, the storage each guest's drink comes
from never changes. On the 8x30 party the trays then carry the drinks twice
as far as an assignment of the picked drinks to the guests would (344.6
against 175.9 m). `Regrouper` lets two runs of one Perform swap a part: the
steps of guest 3's ServeGuest_serve (pick, come, load, deliver) take guest
7's context (the guest, its seat) and guest 7's take guest 3's. The same
robots do the same work at the same places; only the deliveries go to each
other's guests. Pairs are swapped greedily while the robots' total travel
falls. The estimate and the replay judge the rest.

A part's context is what its steps get from outside it: constants, and
variables other steps use too. Two parts swap only when every context value
has its counterpart in the other run (the same parameter of the same Perform
outside the parts, or of the same step inside), variables agree (the same
order), and each run's other steps end before the other's part starts (the
order is taken before its drink is picked).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from compiler import model as m
from runtime.improve_replay import Decoded
from runtime.plan import PlanStep

MAX_SWEEPS = 4  # passes over all pairs; each swaps the pairs that cut travel
Part = tuple[str, str]  # (run, the Perform under it whose steps swap): the first two path elements


def parts_of(steps: list[PlanStep]) -> dict[Part, list[int]]:
    """Indices of the steps below each run's parts (paths of at least three Performs)."""
    out: dict[Part, list[int]] = {}
    for k, s in enumerate(steps):
        if len(s.path) >= 3:
            out.setdefault((s.path[0], s.path[1]), []).append(k)
    return out


def _inner(links: list[tuple[tuple[str, m.Term], ...]], parts: dict[Part, list[int]]) -> dict[int, set[str]]:
    """Per step index, the parameters bound to variables that only steps of its own part use."""
    where: dict[m.Var, set[Part | None]] = {}
    part_of = {k: p for p, ks in parts.items() for k in ks}
    for k, terms in enumerate(links):
        for _, t in terms:
            if isinstance(t, m.Var):
                where.setdefault(t, set()).add(part_of.get(k))
    return {k: {u for u, t in links[k] if isinstance(t, m.Var) and where[t] == {part_of[k]}} for k in part_of}


class Regrouper:
    """Finds the part swaps that cut travel in one exact replay, and the step list after them.

    A part is known by its steps' indices; its run is the one its steps' paths name now (swaps move it).
    """

    def __init__(self, model: m.ProcessModel, d: Decoded) -> None:
        self.model, self.steps, self.links = model, list(d.steps), d.links
        found = parts_of(self.steps)
        self.inner = _inner(d.links, found)
        self.parts = [(key[1], ks) for key, ks in sorted(found.items())]
        self.order = _start_order(self.steps)  # swaps change no start: one order for every candidate

    def regrouped(self) -> list[PlanStep] | None:
        """The steps with the swaps made, in the replay's order; None when no swap cuts travel."""
        steps, travel, swapped = list(self.steps), _travel(self.model, self.steps, self.order), False
        for _ in range(MAX_SWEEPS):
            gained = False
            for a, b in self._pairs():
                new = self._swapped(steps, a, b)
                cost = _travel(self.model, new, self.order) if new is not None else travel
                if cost < travel:
                    steps, travel, gained, swapped = new, cost, True, True  # type: ignore[assignment]
            if not gained:
                break
        return steps if swapped else None

    def _pairs(self) -> Iterable[tuple[list[int], list[int]]]:
        for i, (kind, a) in enumerate(self.parts):
            for other, b in self.parts[i + 1:]:
                if kind == other:
                    yield a, b

    def _swapped(self, steps: list[PlanStep], a: list[int], b: list[int]) -> list[PlanStep] | None:
        """`steps` with parts a and b in each other's runs, or None if their contexts do not correspond."""
        run_a, run_b = steps[a[0]].path[0], steps[b[0]].path[0]
        if run_a == run_b or not (self._in_time(steps, a, run_b, b) and self._in_time(steps, b, run_a, a)):
            return None
        of_a, of_b = self._context(steps, run_a), self._context(steps, run_b)
        forward, back = self._mapping(steps, a, of_a, of_b), self._mapping(steps, b, of_b, of_a)
        if forward is None or back is None:
            return None
        out = list(steps)
        for part, run, values in ((a, run_b, forward), (b, run_a, back)):
            for k in part:
                s = steps[k]
                args = tuple((u, v if u in self.inner[k] else values.get(v, v)) for u, v in s.args)
                out[k] = replace(s, args=args, path=(run,) + s.path[1:])
        return out

    def _mapping(self, steps: list[PlanStep], part: list[int], here: dict[tuple, m.Const],
                 there: dict[tuple, m.Const]) -> dict[m.Const, m.Const] | None:
        """Each context value of `part` (its run's `_context`: `here`) -> its counterpart in the other run
        (`there`); None if one has none or two, or a variable of the runs (the order) differs."""
        out: dict[m.Const, m.Const] = {}
        for key, value in here.items():
            other = there.get(key)
            if other is not None and out.setdefault(value, other) != other:
                return None
        for k in part:
            for u, t in self.links[k]:
                if u in self.inner[k]:
                    continue
                value = dict(steps[k].args).get(u)
                if value is None:
                    continue
                if value not in out or (isinstance(t, m.Var) and out[value].value != value.value):
                    return None
        return out

    def _context(self, steps: list[PlanStep], run: str) -> dict[tuple, m.Const]:
        """(Perform path below the run, parameter) -> value of the run's steps' context arguments."""
        out: dict[tuple, m.Const] = {}
        for k, s in enumerate(steps):
            if s.path and s.path[0] == run:
                inner = self.inner.get(k, ())
                for u, v in s.args:
                    if u not in inner:
                        out[s.path[1:], u] = v
        return out

    @staticmethod
    def _in_time(steps: list[PlanStep], part: list[int], run: str, leaving: list[int]) -> bool:
        """Whether the steps of `run` but those of the part `leaving` it end before `part` starts."""
        first = min(steps[k].start for k in part)
        gone = set(leaving)
        return all(s.end <= first for k, s in enumerate(steps)
                   if s.path and s.path[0] == run and k not in gone)


def _start_order(steps: list[PlanStep]) -> list[int]:
    return sorted(range(len(steps)), key=lambda k: (steps[k].start, steps[k].end))


def _travel(model: m.ProcessModel, steps: list[PlanStep], order: list[int] | None = None) -> int:
    """The robots' total drive ticks along the steps in start order (`order`, if known), from where
    each starts."""
    world = model.world
    at = {uri: r.location for uri, r in world.robots.items()}
    total = 0
    for s in (steps[k] for k in (order if order is not None else _start_order(steps))):
        target = m.drive_target(model.processes[s.process], s.args)
        if target is None or s.robot is None:
            continue
        place = str(target.value)
        if at.get(s.robot) is not None and at[s.robot] != place:
            total += world.travel_ticks(s.robot, at[s.robot], place)
        at[s.robot] = place
    return total
