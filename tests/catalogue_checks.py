"""Evaluate the checks of a catalogue test's expected.json on a plan.

Every key of expected.json has a strict check (what holds for an optimal
plan, or for every valid plan when the key is not in `optimal_only`) and a
weak check (the true fact that remains for any valid plan). `check_plan`
picks one per key and never skips one: a key without a check is a failure.
Names are local names; a pair `[a, a]` means two different steps of a.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from compiler import model as m
from compiler.pipeline import local_name
from runtime.plan import Plan, PlanStep
from runtime.report import construct_owners

META_KEYS = frozenset({"id", "title", "goal", "solvable", "no_plan_reason", "optimal_only"})
# checked by the online-run tests (simulated durations, failures), not on a plan
RUNTIME_KEYS = frozenset({"real_durations", "runtime"})
# a sequential (classical) plan runs one step at a time, so these hold in their weak form only
SEQUENTIAL_WEAK = frozenset({"overlap", "different_robot", "makespan_s", "robots_used"})


@dataclass
class PlanFacts:
    """A plan seen through local names: steps by process, robots, composites on paths."""

    plan: Plan
    owners: dict[str, str]  # construct URI -> name of the composite holding it
    world_robots: frozenset[str]

    @classmethod
    def of_plan(cls, plan: Plan, model: m.ProcessModel) -> PlanFacts:
        """Facts about `plan` in the terms of `model`."""
        robots = frozenset(local_name(uri) for uri in model.world.robots)
        return cls(plan, construct_owners(model), robots)

    def steps(self, name: str) -> list[PlanStep]:
        """The steps of the atomic process with this local name."""
        return [s for s in self.plan.steps if local_name(s.process) == name]

    def names(self, step: PlanStep) -> set[str]:
        """The step's process and every composite on its construct path."""
        return {local_name(step.process)} | {self.owners[u] for u in step.path if u in self.owners}

    def seconds(self, ticks: int) -> float:
        return ticks * self.plan.tick


def robot(step: PlanStep) -> str:
    """Local name of the step's robot, '-' when it has none."""
    return local_name(step.robot) if step.robot else "-"


def overlaps(s: PlanStep, t: PlanStep) -> bool:
    """Whether two steps run at the same time for a while."""
    return s.start < t.end and t.start < s.end


def step_pairs(f: PlanFacts, a: str, b: str) -> Iterator[tuple[PlanStep, PlanStep]]:
    """Every (step of a, step of b) pair of two different steps."""
    for i, s in enumerate(f.plan.steps):
        for j, t in enumerate(f.plan.steps):
            if i != j and local_name(s.process) == a and local_name(t.process) == b:
                yield s, t


def _present(f: PlanFacts, a: str, b: str) -> bool:
    """Both processes occur (two steps when a == b)."""
    return next(step_pairs(f, a, b), None) is not None


def _each_pair(pairs: list[list[str]], test: Callable[[str, str], bool], what: str) -> list[str]:
    return [f"{a}, {b}: {what}" for a, b in pairs if not test(a, b)]


def strict_steps(f: PlanFacts, counts: dict[str, int]) -> list[str]:
    return [f"{n} steps of {p}, expected {want}" for p, want in counts.items()
            if (n := len(f.steps(p))) != want]


def weak_steps(f: PlanFacts, counts: dict[str, int]) -> list[str]:
    """Another branch may be taken, but no step is repeated beyond the optimum's count."""
    return [f"{n} steps of {p}, expected at most {max(want, 1)}" for p, want in counts.items()
            if (n := len(f.steps(p))) > max(want, 1)]


def _ordered(f: PlanFacts, a: str, b: str) -> bool:
    """Every step of b starts no earlier than the end of some step of a."""
    return all(any(t.start >= s.end for s in f.steps(a)) for t in f.steps(b))


def strict_order(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: _present(f, a, b) and _ordered(f, a, b), "not in order")


def weak_order(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: not _present(f, a, b) or _ordered(f, a, b), "not in order")


def strict_overlap(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: any(overlaps(s, t) for s, t in step_pairs(f, a, b)),
                      "never run at the same time")


def no_overlap(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: not any(overlaps(s, t) for s, t in step_pairs(f, a, b)),
                      "run at the same time")


def both_present(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: _present(f, a, b), "not both in the plan")


def _robots(f: PlanFacts, a: str, b: str) -> set[str]:
    return {robot(s) for s in f.steps(a) + f.steps(b)}


def _one_robot(f: PlanFacts, a: str, b: str) -> bool:
    robots = _robots(f, a, b)
    return _present(f, a, b) and len(robots) == 1 and robots <= f.world_robots


def same_robot(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: _one_robot(f, a, b), "not one robot")


def has_robots(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: _robots(f, a, b) <= f.world_robots, "a step without a robot")


def different_robot(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return _each_pair(pairs, lambda a, b: any(robot(s) != robot(t) for s, t in step_pairs(f, a, b)),
                      "never on different robots")


def weak_different_robot(f: PlanFacts, pairs: list[list[str]]) -> list[str]:
    return both_present(f, pairs) + has_robots(f, pairs)


def strict_robot_of(f: PlanFacts, wanted: dict[str, str]) -> list[str]:
    return [f"{p} done by {sorted({robot(s) for s in f.steps(p)})}, expected {r}" for p, r in wanted.items()
            if not f.steps(p) or any(robot(s) != r for s in f.steps(p))]


def weak_robot_of(f: PlanFacts, wanted: dict[str, str]) -> list[str]:
    return [f"{p} has a step without a robot of the world" for p in wanted
            if not f.steps(p) or any(robot(s) not in f.world_robots for s in f.steps(p))]


def strict_robots_used(f: PlanFacts, n: int) -> list[str]:
    used = len(f.plan.robots)
    return [] if used == n else [f"{used} robots used, expected {n}"]


def weak_robots_used(f: PlanFacts, n: int) -> list[str]:
    used = len(f.plan.robots)
    return [] if 1 <= used <= len(f.world_robots) else [f"{used} robots used of {len(f.world_robots)}"]


def strict_makespan(f: PlanFacts, seconds: float) -> list[str]:
    got = f.seconds(f.plan.makespan)
    return [] if abs(got - seconds) < f.plan.tick / 2 else [f"{got:g} s, expected {seconds:g} s"]


def weak_makespan(f: PlanFacts, seconds: float) -> list[str]:
    """No valid plan is shorter than the optimum."""
    got = f.seconds(f.plan.makespan)
    return [] if got > seconds - f.plan.tick / 2 else [f"{got:g} s, shorter than the optimum {seconds:g} s"]


def exactly_one_of(f: PlanFacts, groups: list[list[str]]) -> list[str]:
    seen = set().union(*(f.names(s) for s in f.plan.steps)) if f.plan.steps else set()
    return [f"{sorted(seen & set(g))} occur, expected exactly one of {g}" for g in groups
            if len(seen & set(g)) != 1]


Check = Callable[[PlanFacts, Any], list[str]]
STRICT: dict[str, Check] = {
    "steps": strict_steps, "order": strict_order, "overlap": strict_overlap, "no_overlap": no_overlap,
    "same_robot": same_robot, "different_robot": different_robot, "robot_of": strict_robot_of,
    "robots_used": strict_robots_used, "makespan_s": strict_makespan, "exactly_one_of": exactly_one_of,
}
WEAK: dict[str, Check] = {
    "steps": weak_steps, "order": weak_order, "overlap": both_present, "no_overlap": both_present,
    "same_robot": has_robots, "different_robot": weak_different_robot, "robot_of": weak_robot_of,
    "robots_used": weak_robots_used, "makespan_s": weak_makespan, "exactly_one_of": exactly_one_of,
}


def is_strict(key: str, expected: dict[str, Any], optimal: bool, sequential: bool) -> bool:
    """Whether the key's strict form applies to this plan."""
    if sequential and key in SEQUENTIAL_WEAK:
        return False
    return optimal or key not in expected.get("optimal_only", ())


def sequential_failures(plan: Plan) -> list[str]:
    """A classical plan must run its steps one at a time."""
    failures, busy_until = [], 0
    for step in plan.steps:  # sorted by start
        if step.start < busy_until:
            failures.append(f"{local_name(step.process)} starts while another step runs")
        busy_until = max(busy_until, step.end)
    return failures


def check_plan(expected: dict[str, Any], plan: Plan, model: m.ProcessModel, optimal: bool,
               sequential: bool = False) -> list[str]:
    """Every failed check of `expected` on `plan`, as 'key: what is wrong' lines."""
    facts = PlanFacts.of_plan(plan, model)
    failures = sequential_failures(plan) if sequential else []
    for key, value in expected.items():
        if key in META_KEYS or key in RUNTIME_KEYS:
            continue
        if key not in STRICT:
            failures.append(f"{key}: no check for this key")
            continue
        strict = is_strict(key, expected, optimal, sequential)
        found = (STRICT if strict else WEAK)[key](facts, value)
        failures += [f"{key} ({'strict' if strict else 'weak'}): {why}" for why in found]
    return failures
