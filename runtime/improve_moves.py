"""Neighbourhood moves for the plan improver: change a step list a little.

A move turns a `Draft` (step specs, the Performs' terms each matched in the
last replay, stable step ids, and the values moves set, which the replay's
repair keeps) into another. Moves work on what the replay matched, so they
need no knowledge of the domain:
- relocate: move one step to another place in the list (the list order is
  the order starts are fixed in, so this reorders what a robot does first);
- rebind: give one variable of the program a new value in every step that
  uses it: hand a TakeOrder (FindGuest and AskOrder share its robot) to
  another capable robot, serve another can of the same kind, meet at another
  storage location; values that depended on the old one are repaired.
Steps are drawn mostly from the critical chain (what the makespan waits on).
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, replace

from compiler import model as m
from compiler.world import AT
from runtime.improve_replay import Decoded
from runtime.plan import PlanStep
from runtime.program import type_ok
from runtime.timeline import State, Timeline, solutions

CRITICAL_SHARE = 0.7  # how often a move starts from a step the makespan waits on
REBIND_TRIES = 4  # new values tried for a variable before the move gives up


Terms = tuple[tuple[str, m.Term], ...]


@dataclass(frozen=True)
class Draft:
    """A step list to try: specs (times are estimates), matched terms, ids, pinned (id, parameter)."""

    specs: tuple[PlanStep, ...]
    links: tuple[Terms, ...]
    ids: tuple[int, ...]
    pins: frozenset[tuple[int, str]] = frozenset()

    @classmethod
    def of(cls, d: Decoded, ids: list[int]) -> Draft:
        """The draft of an exact replay."""
        return cls(tuple(d.steps), tuple(d.links), tuple(ids))

    def with_specs(self, specs: list[PlanStep]) -> Draft:
        return replace(self, specs=tuple(specs))

    def spec_pins(self) -> frozenset[tuple[int, str]]:
        """The pins by list position, as the replay takes them."""
        where = {sid: k for k, sid in enumerate(self.ids)}
        return frozenset((where[sid], uri) for sid, uri in self.pins if sid in where)


def critical_chain(steps: tuple[PlanStep, ...]) -> list[int]:
    """Indices of a chain of steps, each starting when the one before ends, up to the last end."""
    if not steps:
        return []
    i = max(range(len(steps)), key=lambda k: (steps[k].end, -k))
    chain = [i]
    while steps[i].start > 0:
        before = [k for k in range(len(steps)) if steps[k].end == steps[i].start]
        if not before:
            break
        i = max(before, key=lambda k: steps[k].duration)
        chain.append(i)
    return chain


def pick_step(d: Draft, rng: random.Random) -> int:
    """A step index: from the critical chain most of the time, else any."""
    chain = critical_chain(d.specs)
    if chain and rng.random() < CRITICAL_SHARE:
        return rng.choice(chain)
    return rng.randrange(len(d.specs))


def _moved(items: tuple, i: int, j: int) -> tuple:
    out = list(items)
    out.insert(j, out.pop(i))
    return tuple(out)


def relocate(d: Draft, model: m.ProcessModel, rng: random.Random) -> Draft | None:
    """Move one step to another position in the list."""
    if len(d.specs) < 2:
        return None
    i = pick_step(d, rng)
    j = rng.randrange(len(d.specs) - 1)
    j = j + 1 if j >= i else j
    return replace(d, specs=_moved(d.specs, i, j), links=_moved(d.links, i, j), ids=_moved(d.ids, i, j))


def var_uses(d: Draft) -> dict[m.Var, list[tuple[int, str]]]:
    """For each program variable the steps matched: (step index, parameter URI) that use it."""
    uses: dict[m.Var, list[tuple[int, str]]] = {}
    for k, terms in enumerate(d.links):
        for uri, term in terms:
            if isinstance(term, m.Var):
                uses.setdefault(term, []).append((k, uri))
    return uses


def _fits_everywhere(value: m.Const, var: m.Var, uses: list[tuple[int, str]], d: Draft,
                     model: m.ProcessModel) -> bool:
    """Whether `value` may fill every use of `var` (types, and capabilities where it acts)."""
    world = model.world
    if not type_ok(var.type, value, world):
        return False
    for k, uri in uses:
        proc = model.processes[d.specs[k].process]
        if not type_ok(proc.parameter(uri).type, value, world):
            return False
        if isinstance(proc, m.AtomicProcess) and uri == proc.agent:
            robot = world.robots.get(str(value.value))
            if robot is None or not all(robot.has_capability(c) for c in proc.requires):
                return False
    return True


def _inputs(d: Draft, i: int, model: m.ProcessModel) -> list[m.Var]:
    """The variables of step i that only inputs use (an output's value is the process's to give)."""
    outputs = {t for step, terms in zip(d.specs, d.links, strict=True) for u, t in terms
               if model.processes[step.process].parameter(u).role is not m.Role.INPUT}
    return [t for _, t in d.links[i] if isinstance(t, m.Var) and t not in outputs]


def rebind(d: Draft, model: m.ProcessModel, rng: random.Random) -> Draft | None:
    """Give one variable of a step a new value in every step that uses it."""
    i = pick_step(d, rng)
    variables = _inputs(d, i, model)
    if not variables:
        return None
    var = rng.choice(variables)
    uses = var_uses(d)[var]
    current = dict(d.specs[i].args)[dict((t, u) for u, t in d.links[i])[var]]
    pool = [m.Const(x.uri) for x in model.world.individuals() if x.uri != current.value]
    options = [v for v in pool if _fits_everywhere(v, var, uses, d, model)]
    if not options:
        return None
    first = min(k for k, _ in uses)
    rng.shuffle(options)
    for value in options[:REBIND_TRIES]:
        fits = _static_ok(d, var, value, uses, model)
        extra = _first_fit(d, first, var, value, uses, model) if fits else None
        if extra is not None:
            break
    else:
        return None
    specs = list(d.specs)
    for k, uri in uses:
        specs[k] = _set_args(specs[k], {uri: value}, model)
    specs[first] = _set_args(specs[first], extra, model)
    pins = {(d.ids[k], uri) for k, uri in uses} | {(d.ids[first], uri) for uri in extra}
    return replace(d, specs=tuple(specs), pins=d.pins | pins)


def _static_ok(d: Draft, var: m.Var, value: m.Const, uses: list[tuple[int, str]],
               model: m.ProcessModel) -> bool:
    """Whether every user's preconditions on facts no process changes (a can's kind) hold with `value`."""
    changed = {e.atom.predicate for p in model.atomic for r in p.results for e in r.effects}
    changed |= {AT, m.FINISHED}
    state = State(frozenset(model.world.facts), model.world)
    counts = var_uses(d)
    for k in sorted({k for k, _ in uses}):
        proc = model.processes[d.specs[k].process]
        fixed = [c for c in _conjuncts(proc.preconditions)
                 if isinstance(c, m.Atom) and c.predicate not in changed]
        if not fixed:
            continue
        step = _set_args(d.specs[k], {u: value for kk, u in uses if kk == k}, model)
        open_ = {u for u, t in d.links[k] if isinstance(t, m.Var) and t != var and len(counts[t]) == 1}
        env = {p.var: v for p in proc.parameters for u, v in step.args if u == p.uri and u not in open_}
        if not state.holds(m.And(tuple(fixed)), env):
            return False
    return True


def _conjuncts(c: m.Condition) -> list[m.Condition]:
    return [x for a in c.args for x in _conjuncts(a)] if isinstance(c, m.And) else [c]


def _first_fit(d: Draft, k: int, var: m.Var, value: m.Const, uses: list[tuple[int, str]],
               model: m.ProcessModel) -> dict[str, m.Const] | None:
    """Values for the first user of `var` that make its preconditions hold with `value`, or None.

    Its one-off arguments (used by no other step, e.g. where a can is picked
    up) keep their value if it still fits, else take one that does.
    """
    proc, step = model.processes[d.specs[k].process], d.specs[k]
    if not isinstance(proc, m.AtomicProcess) or proc.preconditions == m.TRUE:
        return {}
    step = _set_args(step, {u: value for kk, u in uses if kk == k}, model)
    counts = var_uses(d)
    open_ = {u for u, t in d.links[k] if isinstance(t, m.Var) and t != var and len(counts[t]) == 1}
    env = {p.var: v for p in proc.parameters for u, v in step.args if u == p.uri and u not in open_}
    state = Timeline(model, d.specs).state_at(step.start)
    now = {p.var: v for p in proc.parameters for u, v in step.args if u == p.uri}
    if state.holds(proc.preconditions, now):
        return {}
    found = next(solutions(proc.preconditions, state, env), None)
    if found is None:
        return None
    return {p.uri: found[p.var] for p in proc.parameters if p.uri in open_ and p.var in found}


def _set_args(step: PlanStep, values: dict[str, m.Const], model: m.ProcessModel) -> PlanStep:
    """The step with some arguments changed (and its robot, when one is the agent)."""
    if not values:
        return step
    args = tuple((u, values.get(u, v)) for u, v in step.args)
    proc = model.processes[step.process]
    agent = proc.agent if isinstance(proc, m.AtomicProcess) else None
    robot = str(values[agent].value) if agent in values else step.robot
    return replace(step, args=args, robot=robot)


MoveFn = Callable[[Draft, m.ProcessModel, random.Random], "Draft | None"]
MOVES: dict[str, MoveFn] = {"relocate": relocate, "rebind": rebind}
WEIGHTS: dict[str, float] = {"relocate": 0.6, "rebind": 0.4}


def create_move(name: str) -> MoveFn:
    """The move function registered under `name`."""
    try:
        return MOVES[name]
    except KeyError:
        raise ValueError(f"unknown move {name!r} (known: {', '.join(MOVES)})") from None
