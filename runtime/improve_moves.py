"""Neighbourhood moves for the plan improver: change a decoded step list a little.

A move returns the new spec list, how many leading steps it left untouched
(their replay is reused) and the values it set (the replay's repair keeps
them). Moves work on what the replay matched, so they need no knowledge of
the domain:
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
from runtime.improve_replay import NO_PINS, Decoded, Pins
from runtime.plan import PlanStep
from runtime.program import type_ok

CRITICAL_SHARE = 0.7  # how often a move starts from a step the makespan waits on


@dataclass(frozen=True)
class Move:
    """A candidate list: the specs, the untouched prefix length and the pinned values."""

    name: str
    specs: list[PlanStep]
    keep: int
    pins: Pins = NO_PINS


def critical_chain(steps: list[PlanStep]) -> list[int]:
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


def pick_step(d: Decoded, rng: random.Random) -> int:
    """A step index: from the critical chain most of the time, else any."""
    chain = critical_chain(d.steps)
    if chain and rng.random() < CRITICAL_SHARE:
        return rng.choice(chain)
    return rng.randrange(len(d.steps))


def relocate(d: Decoded, model: m.ProcessModel, rng: random.Random) -> Move | None:
    """Move one step to another position in the list."""
    if len(d.steps) < 2:
        return None
    i = pick_step(d, rng)
    j = rng.randrange(len(d.steps) - 1)
    j = j + 1 if j >= i else j
    specs = list(d.steps)
    specs.insert(j, specs.pop(i))
    return Move("relocate", specs, min(i, j))


def var_uses(d: Decoded) -> dict[m.Var, list[tuple[int, str]]]:
    """For each program variable the steps matched: (step index, parameter URI) that use it."""
    uses: dict[m.Var, list[tuple[int, str]]] = {}
    for k, terms in enumerate(d.links):
        for uri, term in terms:
            if isinstance(term, m.Var):
                uses.setdefault(term, []).append((k, uri))
    return uses


def _fits_everywhere(value: m.Const, var: m.Var, uses: list[tuple[int, str]], d: Decoded,
                     model: m.ProcessModel) -> bool:
    """Whether `value` may fill every use of `var` (types, and capabilities where it acts)."""
    world = model.world
    if not type_ok(var.type, value, world):
        return False
    for k, uri in uses:
        proc = model.processes[d.steps[k].process]
        if not type_ok(proc.parameter(uri).type, value, world):
            return False
        if isinstance(proc, m.AtomicProcess) and uri == proc.agent:
            robot = world.robots.get(str(value.value))
            if robot is None or not all(robot.has_capability(c) for c in proc.requires):
                return False
    return True


def _inputs(step: PlanStep, terms, model: m.ProcessModel) -> list[m.Var]:
    proc = model.processes[step.process]
    return [t for u, t in terms if isinstance(t, m.Var) and proc.parameter(u).role is m.Role.INPUT]


def rebind(d: Decoded, model: m.ProcessModel, rng: random.Random) -> Move | None:
    """Give one variable of a step a new value in every step that uses it."""
    i = pick_step(d, rng)
    variables = _inputs(d.steps[i], d.links[i], model)
    if not variables:
        return None
    var = rng.choice(variables)
    uses = var_uses(d)[var]
    current = dict(d.steps[i].args)[dict((t, u) for u, t in d.links[i])[var]]
    pool = [m.Const(x.uri) for x in model.world.individuals() if x.uri != current.value]
    options = [v for v in pool if _fits_everywhere(v, var, uses, d, model)]
    if not options:
        return None
    value = rng.choice(options)
    specs = list(d.steps)
    for k, uri in uses:
        specs[k] = _set_arg(specs[k], uri, value, model)
    return Move("rebind", specs, min(k for k, _ in uses), Pins(uses))


def _set_arg(step: PlanStep, uri: str, value: m.Const, model: m.ProcessModel) -> PlanStep:
    """The step with one argument changed (and its robot, when that argument is the agent)."""
    args = tuple((u, value if u == uri else v) for u, v in step.args)
    proc = model.processes[step.process]
    robot = str(value.value) if isinstance(proc, m.AtomicProcess) and proc.agent == uri else step.robot
    return replace(step, args=args, robot=robot)


MoveFn = Callable[[Decoded, m.ProcessModel, random.Random], "Move | None"]
MOVES: dict[str, MoveFn] = {"relocate": relocate, "rebind": rebind}
WEIGHTS: dict[str, float] = {"relocate": 0.6, "rebind": 0.4}


def create_move(name: str) -> MoveFn:
    """The move function registered under `name`."""
    try:
        return MOVES[name]
    except KeyError:
        raise ValueError(f"unknown move {name!r} (known: {', '.join(MOVES)})") from None
