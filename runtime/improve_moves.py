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
  storage location; one-off values of the first step that uses it (where the
  can stands) follow, and a can another group held is swapped with it.
Steps are drawn mostly from the critical chain (what the makespan waits on).
Moves check only what is cheap (types, capabilities, facts no process
changes, the world as it starts); the estimate and the replay judge the rest.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, replace

from compiler import model as m
from compiler.world import AT
from runtime.improve_replay import Decoded
from runtime.memo import per_model
from runtime.plan import PlanStep
from runtime.timeline import State, same_value, solutions, step_env

CRITICAL_SHARE = 0.7  # how often a move starts from a step the makespan waits on
REBIND_TRIES = 4  # new values tried for a variable before the move gives up


Terms = tuple[tuple[str, m.Term], ...]


@dataclass(frozen=True)
class Context:
    """What moves consult besides the draft: the model, the learnt predecessors of a step id, the estimate."""

    model: m.ProcessModel
    preds: Callable[[int], frozenset[int]]
    schedule: Callable[[tuple, tuple], list | None] | None = None  # Estimator.schedule(specs, ids)


@dataclass(frozen=True)
class Draft:
    """A step list to try: specs, matched terms, ids, pinned (id, parameter), estimated (start, duration)s.

    The specs keep the times of the replay they came from (the estimate's
    are in `slots`), so unchanged specs stay the same objects from draft to draft.
    """

    specs: tuple[PlanStep, ...]
    links: tuple[Terms, ...]
    ids: tuple[int, ...]
    pins: frozenset[tuple[int, str]] = frozenset()
    slots: tuple[tuple[int, int], ...] = ()

    @classmethod
    def of(cls, d: Decoded, ids: list[int]) -> Draft:
        """The draft of an exact replay."""
        slots = tuple((s.start, s.duration) for s in d.steps)
        return cls(tuple(d.steps), tuple(d.links), tuple(ids), slots=slots)

    def with_slots(self, slots: list[tuple[int, int]]) -> Draft:
        """The same draft with new estimated times."""
        return replace(self, slots=tuple(slots))

    def permuted(self, order: list[int]) -> Draft:
        """The draft whose k-th entry is this one's entry order[k]."""
        return Draft(tuple(self.specs[k] for k in order), tuple(self.links[k] for k in order),
                     tuple(self.ids[k] for k in order), self.pins, tuple(self.slots[k] for k in order))

    def spec_pins(self) -> frozenset[tuple[int, str]]:
        """The pins by list position, as the replay takes them."""
        where = {sid: k for k, sid in enumerate(self.ids)}
        return frozenset((where[sid], uri) for sid, uri in self.pins if sid in where)


def critical_chain(slots: tuple[tuple[int, int], ...]) -> list[int]:
    """Indices of a chain of steps, each starting when the one before ends, up to the last end."""
    if not slots:
        return []
    ending: dict[int, list[int]] = {}
    for k, (t, d) in enumerate(slots):
        ending.setdefault(t + d, []).append(k)
    i = max(range(len(slots)), key=lambda k: (sum(slots[k]), -k))
    chain = [i]
    while slots[i][0] > 0 and slots[i][0] in ending and len(chain) <= len(slots):
        i = max(ending[slots[i][0]], key=lambda k: slots[k][1])
        chain.append(i)
    return chain


def pick_step(d: Draft, rng: random.Random) -> int:
    """A step index: from the critical chain most of the time, else any."""
    chain = critical_chain(d.slots)
    if chain and rng.random() < CRITICAL_SHARE:
        return rng.choice(chain)
    return rng.randrange(len(d.specs))


def _moved(items: tuple, i: int, j: int) -> tuple:
    out = list(items)
    out.insert(j, out.pop(i))
    return tuple(out)


def moved(d: Draft, i: int, j: int) -> Draft:
    """The draft with step i moved to index j (of the list without it)."""
    return replace(d, specs=_moved(d.specs, i, j), links=_moved(d.links, i, j), ids=_moved(d.ids, i, j),
                   slots=_moved(d.slots, i, j))


def relocate(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """Move one step to another position in the list, after its predecessors and before its successors."""
    if len(d.specs) < 2:
        return None
    i = pick_step(d, rng)
    lo, hi = window(d, i, ctx)
    places = [j for j in range(lo, hi + 1) if j != i]
    if not places:
        return None
    return moved(d, i, rng.choice(places))


def window(d: Draft, i: int, ctx: Context) -> tuple[int, int]:
    """Where step i may go: the first and last index in the list without it (learnt order kept)."""
    sid, before = d.ids[i], ctx.preds(d.ids[i])
    lo, hi = 0, len(d.ids) - 1
    for k, other in enumerate(d.ids):
        if k == i:
            continue
        pos = k if k < i else k - 1
        if other in before:
            lo = max(lo, pos + 1)
        elif sid in ctx.preds(other):
            hi = min(hi, pos)
    return lo, hi


def var_uses(d: Draft) -> dict[m.Var, list[tuple[int, str]]]:
    """For each program variable the steps matched: (step index, parameter URI) that use it."""
    uses: dict[m.Var, list[tuple[int, str]]] = {}
    for k, terms in enumerate(d.links):
        for uri, term in terms:
            if isinstance(term, m.Var):
                uses.setdefault(term, []).append((k, uri))
    return uses


def _fits_everywhere(value: str, uses: list[tuple[int, str]], d: Draft, model: m.ProcessModel) -> bool:
    """Whether individual `value` may fill every use (parameter types, capabilities where it acts)."""
    types = _types(model)[value]
    for k, uri in uses:
        proc = model.processes[d.specs[k].process]
        cls = proc.parameter(uri).type
        if cls != OWL_THING and cls not in types:
            return False
        if isinstance(proc, m.AtomicProcess) and uri == proc.agent:
            robot = model.world.robots.get(value)
            if robot is None or not all(robot.has_capability(c) for c in proc.requires):
                return False
    return True


OWL_THING = "http://www.w3.org/2002/07/owl#Thing"
@per_model
def _types(model: m.ProcessModel) -> dict[str, frozenset[str]]:
    """Each individual's types (cached per model: the world's lookup is a linear scan)."""
    return {i.uri: i.types for i in model.world.individuals()}


def _inputs(d: Draft, i: int, model: m.ProcessModel) -> list[m.Var]:
    """The variables of step i that only inputs use (an output's value is the process's to give)."""
    outputs = {t for step, terms in zip(d.specs, d.links, strict=True) for u, t in terms
               if model.processes[step.process].parameter(u).role is not m.Role.INPUT}
    return [t for _, t in d.links[i] if isinstance(t, m.Var) and t not in outputs]


def rebind(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """Give one variable of a step a new value in every step that uses it."""
    model = ctx.model
    i = pick_step(d, rng)
    variables = _inputs(d, i, model)
    if not variables:
        return None
    var = rng.choice(variables)
    counts = var_uses(d)
    uses = counts[var]
    current = dict(d.specs[i].args)[dict((t, u) for u, t in d.links[i])[var]]
    if var.type.startswith(m.XSD):
        return None  # data values are the program's to give
    options = [m.Const(uri) for uri, types in _types(model).items() if uri != current.value
               and (var.type == OWL_THING or var.type in types) and _fits_everywhere(uri, uses, d, model)]
    rng.shuffle(options)
    change = _Rebinding(d, model, var, uses, counts)
    for value in options[:REBIND_TRIES]:
        extra = change.first_fit(value) if change.static_ok(value) else None
        if extra is not None:
            return change.swapped(value, current, change.apply(value, extra))
    return None


@dataclass
class _Rebinding:
    """One variable of a draft about to get a new value: the checks, and the new draft."""

    d: Draft
    model: m.ProcessModel
    var: m.Var
    uses: list[tuple[int, str]]
    counts: dict[m.Var, list[tuple[int, str]]]

    @property
    def first(self) -> int:
        """The list index of the first step that uses the variable."""
        return min(k for k, _ in self.uses)

    def step(self, k: int, value: m.Const) -> PlanStep:
        """Step k with the variable's uses set to `value`."""
        return _set_args(self.d.specs[k], {u: value for kk, u in self.uses if kk == k}, self.model)

    def env(self, k: int, step: PlanStep) -> dict[m.Var, m.Const]:
        """The step's bindings, its one-off arguments left open (used by no other step)."""
        open_ = self.one_off(k)
        proc = self.model.processes[step.process]
        return {p.var: v for p in proc.parameters for u, v in step.args if u == p.uri and u not in open_}

    def one_off(self, k: int) -> set[str]:
        """Parameters of step k bound to variables no other step uses."""
        return {u for u, t in self.d.links[k]
                if isinstance(t, m.Var) and t != self.var and len(self.counts[t]) == 1}

    def static_ok(self, value: m.Const) -> bool:
        """Whether every user's preconditions on facts no process changes (a can's kind) hold."""
        fixed_preds, state = _statics(self.model)
        for k in sorted({k for k, _ in self.uses}):
            proc = self.model.processes[self.d.specs[k].process]
            fixed = [c for c in m.conjuncts(proc.preconditions)
                     if isinstance(c, m.Atom) and c.predicate in fixed_preds]
            if fixed and not state.holds(m.And(tuple(fixed)), self.env(k, self.step(k, value))):
                return False
        return True

    def first_fit(self, value: m.Const) -> dict[str, m.Const] | None:
        """Values for the first user's one-off arguments that make its preconditions hold, or None.

        They keep their value if it still fits (where a can is picked up).
        """
        k = self.first
        step, proc = self.step(k, value), self.model.processes[self.d.specs[k].process]
        if not isinstance(proc, m.AtomicProcess) or proc.preconditions == m.TRUE:
            return {}
        state = _statics(self.model)[1]  # the world as it starts: where each can stands
        if state.holds(proc.preconditions, step_env(proc, step)):
            return {}
        found = next(solutions(proc.preconditions, state, self.env(k, step)), None)
        if found is None:
            return None
        return {p.uri: found[p.var] for p in proc.parameters if p.uri in self.one_off(k) and p.var in found}

    def apply(self, value: m.Const, extra: dict[str, m.Const]) -> Draft:
        """The draft with the new value everywhere (and the first user's repaired one-offs), pinned."""
        d, k = self.d, self.first
        specs = list(d.specs)
        for kk, uri in self.uses:
            specs[kk] = _set_args(specs[kk], {uri: value}, self.model)
        specs[k] = _set_args(specs[k], extra, self.model)
        pins = {(d.ids[kk], uri) for kk, uri in self.uses} | {(d.ids[k], uri) for uri in extra}
        return replace(d, specs=tuple(specs), pins=d.pins | pins)


    def swapped(self, value: m.Const, old: m.Const, d: Draft) -> Draft:
        """A thing (not a robot or place) another variable holds in the same role gets `old` back.

        Two serve groups cannot use one can: taking another group's can is a swap.
        """
        world = self.model.world
        if str(value.value) in world.robots or str(value.value) in world.locations:
            return d
        roles = {u for _, u in self.uses}
        others = [v for v, uses in self.counts.items() if v != self.var and
                  any(u in roles and same_value(dict(d.specs[k].args)[u], value) for k, u in uses)]
        specs = list(d.specs)
        pins = set(d.pins)
        for other in others:
            for k, u in self.counts[other]:
                specs[k] = _set_args(specs[k], {u: old}, self.model)
                pins.add((d.ids[k], u))
        return replace(d, specs=tuple(specs), pins=frozenset(pins))


@per_model
def _statics(model: m.ProcessModel) -> tuple[frozenset[str], State]:
    """Predicates no process changes, and the initial state (cached per model)."""
    changed = {e.atom.predicate for p in model.atomic for r in p.results for e in r.effects}
    used = {a.predicate for p in model.atomic for a in m.atoms(p.preconditions)}
    return frozenset(used - changed - {AT, m.FINISHED}), State(frozenset(model.world.facts), model.world)



def _set_args(step: PlanStep, values: dict[str, m.Const], model: m.ProcessModel) -> PlanStep:
    """The step with some arguments changed (and its robot, when one is the agent)."""
    if not values:
        return step
    args = tuple((u, values.get(u, v)) for u, v in step.args)
    proc = model.processes[step.process]
    agent = proc.agent if isinstance(proc, m.AtomicProcess) else None
    robot = str(values[agent].value) if agent in values else step.robot
    return replace(step, args=args, robot=robot)


def rebind_and_relocate(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """A rebind, then each step that changed moves to a random place (a robot's new work fits elsewhere)."""
    new = rebind(d, ctx, rng)
    if new is None:
        return None
    changed = [sid for sid, a, b in zip(new.ids, d.specs, new.specs, strict=True) if a is not b]
    for sid in changed:
        i = new.ids.index(sid)
        lo, hi = window(new, i, ctx)
        j = rng.randint(lo, hi) if lo <= hi else i  # lo > hi: learnt orders contradict, stay
        if j != i:
            new = moved(new, i, j)
    return new
