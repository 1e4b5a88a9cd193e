"""The remaining program after executed steps, as a model and goal the encodings compile (replanning).

`residual(model, goal, executed, now)` progresses the goal program past the
executed steps with the validator's interpreter (runtime.program), turns
what remains of one configuration back into a control construct, and wraps
it in a synthetic composite over a world that is the current state. Any
encoding compiles the result like any other goal, and `validate` checks its
plans against the same residual program.

What the caller says about time: every step passed in has ended (its
modelled or observed effects hold); a step still running must be passed
either as done, with its modelled effects, or not at all. Committed running
actions (fixed start, resources still busy) are the executive's business:
it passes them as done once they end, and keeps their resources out of new
plans until then. The residual problem's time 0 is `now`.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any

from compiler import model as m
from compiler.encodings.common import AT
from compiler.errors import ModelError
from runtime import program as pg
from runtime.deadends import Situation, dead_end, situation
from runtime.execution import StepResult, StepStatus
from runtime.plan import PlanStep
from runtime.timeline import step_env

log = logging.getLogger(__name__)

URI_MARK = "-r"  # residual constructs get "<uri>-r<n>": unique, and never a model construct's URI
VAR_MARK = "~"  # a second instance of a variable in the residual: "<id>~<n>"


# ------------------------------------------------------------ outcomes ----
Executed = StepResult | PlanStep | tuple
"""A StepResult, a bare PlanStep (succeeded as planned) or a (step, succeeded, outputs) tuple."""


def as_result(item: Executed) -> StepResult:
    """Read one executed item as a StepResult (tuples: succeeded is a bool or a StepStatus)."""
    if isinstance(item, StepResult):
        return item
    if isinstance(item, PlanStep):
        return StepResult(item, StepStatus.SUCCEEDED, item.start, item.end)
    step, ok, *rest = item
    status = ok if isinstance(ok, StepStatus) else (
        StepStatus.SUCCEEDED if ok else StepStatus.FAILED)
    outputs = rest[0] if rest else ()
    outputs = tuple(outputs.items()) if isinstance(outputs, dict) else tuple(outputs)
    message = "" if status is StepStatus.SUCCEEDED else f"reported {status.value}"
    return StepResult(step, status, step.start, step.end, outputs, message)


def as_executed(result: StepResult) -> PlanStep:
    """The step as it happened: real start and end, observed outputs in place of planned values."""
    outputs = result.outputs if result.ok else ()
    args = dict(result.step.args) | dict(outputs)
    return replace(result.step, start=result.start, duration=result.end - result.start,
                   args=tuple(args.items()))


# ------------------------------------------------------------ residual ----
@dataclass
class Residual:
    """The remaining program as a plannable model and goal, from the current state."""

    model: m.ProcessModel  # the model's processes plus the synthetic composite; world = now
    goal: m.Goal  # the synthetic composite, inputs bound to the values already chosen
    done: bool  # the remaining program may stop in the current state: nothing must still run
    now: int = 0  # the instant the residual problem's time 0 stands for
    program: pg.Program | None = None  # the goal program progressed past the succeeded steps
    remaining: m.Construct | None = None  # the synthetic composite's body


def residual(model: m.ProcessModel, goal: m.Goal, executed: Iterable[Executed],
             now: int = 0) -> Residual:
    """The program left after `executed` (sorted or not), compiled-ready from the current state.

    Succeeded steps count with their real start and end and observed outputs
    (an observed output binds the Perform's variable, so later steps use it in
    place of the assumed value); variables bound by them become constants of
    the remaining program. Failed and refused steps do not count as executed:
    their Perform stays in the remaining program (a loop such as `while not
    finished(a2) do a2` retries it) and they have no effects; a failure also
    retracts the step's finished atom (a refusal never started).

    When the interpreter keeps several configurations (ambiguous executions),
    the one chosen is a final one if any, else one that is no dead end
    (runtime.deadends: a step needs a fact nothing can bring about any more,
    e.g. a PickUp of an empty can read as fetching it for a guest), then the
    one with the fewest constructs left, ties by the interpreter's order
    (earlier branches first).
    Dropping the others is safe: every call progresses the original program
    again from all executed steps.
    """
    results = [as_result(x) for x in executed]
    succeeded = [as_executed(r) for r in results if r.ok]
    program = pg.progress(pg.initial_program(model, goal), succeeded)
    failed = [as_executed(r) for r in results if r.status is StepStatus.FAILED]
    world = current_world(model.world, program, failed)
    node, env = _pick(program, world)
    body = _remaining(node)
    bind = _binder(model, goal, env, body)
    body = fresh_uris(pg.subst_construct(body, bind))
    proc = _synthetic(model, goal, body)
    processes = {**model.processes, proc.uri: proc}
    rest = m.ProcessModel(processes, world, list(model.sources), model.owls_version)
    rest_goal = m.Goal(proc.uri, _goal_inputs(model, goal, env))
    # final in the current state: a retracted finished atom may reopen a loop the steps closed
    done = pg.final(pg.initial_program(rest, rest_goal))
    log.info("residual after %d steps (%d did not succeed): %d constructs left, done=%s",
             len(results), len(results) - len(succeeded), _size(body), done)
    return Residual(rest, rest_goal, done, now, program, body)


def _size(c: m.Construct | None) -> int:
    return 0 if c is None else sum(1 for _ in m.walk(c))


def _pick(program: pg.Program, world: m.World) -> pg.Config:
    """One configuration (see `residual`; `world` is now); a dead-end reading only when all are."""
    ranked, sit = [], situation(program.model, frozenset(world.facts))
    for i, config in enumerate(program.configs):
        final = pg.final(replace(program, configs=(config,)))
        body = _remaining(config[0])
        dead = not final and len(program.configs) > 1 and _dead(sit, body, config[1])
        ranked.append((not final, dead, _size(body), i, config))
    best = min(ranked, key=lambda r: r[:4])
    if len(ranked) > 1:
        log.debug("%d configurations (%d dead ends), chose #%d", len(ranked),
                  sum(r[1] for r in ranked), best[3])
    return best[4]


def _dead(sit: Situation, body: m.Construct | None, env: pg.Bindings) -> bool:
    """Whether a configuration's remaining program, with its bindings, is a dead end."""
    values = dict(env)
    return dead_end(sit, pg.subst_construct(body, lambda v: values.get(v, v)))


# --------------------------------------------------- node -> construct ----
def _remaining(node: pg.Node) -> m.Construct | None:
    """What is left of an interpreter node, as a construct (None: nothing)."""
    return _REMAINING[type(node)](node)


def _group(kind: type, uri: str, parts: list[m.Construct | None]) -> m.Construct | None:
    """`kind(parts)` without the empty parts; one part stands for itself."""
    kept = tuple(p for p in parts if p is not None)
    if len(kept) <= 1:
        return kept[0] if kept else None
    return kind(uri, kept)


def _remaining_seq(node: pg.Seq) -> m.Construct | None:
    # released Split branches run alongside the rest; whatever contains the Sequence waits for them
    main = _group(m.Sequence, node.uri, [_remaining(node.current)] + [c for c, _ in node.rest])
    return _group(m.SplitJoin, node.uri, [_remaining(d) for d in node.detached] + [main])


def _remaining_par(node: pg.Par) -> m.Construct | None:
    return _group(m.SplitJoin, node.uri, [_remaining(b) for b in node.branches])


def _remaining_any_order(node: pg.AnyOrd) -> m.Construct | None:
    # the child under way holds the lock: it finishes before any other child starts
    current = _remaining(node.current) if node.current is not None else None
    return _group(m.Sequence, node.uri,
                  [current, _group(m.AnyOrder, node.uri, list(node.pending))])


def _remaining_guard(node: pg.Guard) -> m.Construct | None:
    body = _remaining(node.body)
    if node.expect:
        return m.IfThenElse(node.uri, node.condition, body, None)
    return m.IfThenElse(node.uri, node.condition, None, body)


_REMAINING: dict[type, Callable[[Any], m.Construct | None]] = {
    pg.Empty: lambda n: None, pg.Done: lambda n: None,
    pg.Waiting: lambda n: n.perform, pg.Pending: lambda n: n.construct,
    pg.Seq: _remaining_seq, pg.Par: _remaining_par, pg.AnyOrd: _remaining_any_order,
    pg.Guard: _remaining_guard,
}


# ------------------------------------------------------------ variables ---
def _goal_var(param: m.Parameter) -> m.Var:
    """The variable the interpreter gives a free goal parameter."""
    return m.Var(param.uri + pg.INSTANCE + "goal", param.type)


def _binder(model: m.ProcessModel, goal: m.Goal, env: pg.Bindings,
            body: m.Construct | None) -> Callable[[m.Var], m.Term]:
    """Bound variables -> their constants; free ones -> clean ids (goal parameters: their own)."""
    values = dict(env)
    names = {_goal_var(p).id: p.uri for p in model.process(goal.process).parameters}
    taken = set(names.values())
    for c in m.walk(body) if body is not None else ():
        for vid in sorted(pg.own_vars(c)):
            if vid not in names:
                names[vid] = _clean_id(vid, taken)
                taken.add(names[vid])

    def bind(v: m.Var) -> m.Term:
        return values[v] if v in values else m.Var(names.get(v.id, v.id), v.type)
    return bind


def _clean_id(vid: str, taken: set[str]) -> str:
    """An id without the interpreter's instance tags (which the validator's loop renaming strips)."""
    base = vid.split(pg.INSTANCE, 1)[0]
    name, n = base, 1
    while name in taken:
        n += 1
        name = f"{base}{VAR_MARK}{n}"
    return name


def _goal_inputs(model: m.ProcessModel, goal: m.Goal,
                 env: pg.Bindings) -> tuple[tuple[str, m.Term], ...]:
    """The goal's given inputs plus those the executed steps bound."""
    given, values = dict(goal.inputs), dict(env)
    for p in model.process(goal.process).inputs:
        if p.uri not in given and _goal_var(p) in values:
            given[p.uri] = values[_goal_var(p)]
    return tuple(given.items())


# --------------------------------------------------------------- shapes ---
def fresh_uris(c: m.Construct | None, mark: str = URI_MARK) -> m.Construct | None:
    """Every construct renamed `<uri><mark><n>` (pre-order): encodings key tasks and locks by URI."""
    counter = itertools.count()

    def rename(x: m.Construct | None) -> m.Construct | None:
        if x is None:
            return None
        uri = f"{x.uri}{mark}{next(counter)}"
        if isinstance(x, m.LIST_CONSTRUCTS):
            return replace(x, uri=uri, children=tuple(rename(k) for k in x.children))
        if isinstance(x, m.IfThenElse):
            return replace(x, uri=uri, then=rename(x.then), orelse=rename(x.orelse))
        if isinstance(x, (m.RepeatWhile, m.RepeatUntil)):
            return replace(x, uri=uri, body=rename(x.body))
        return replace(x, uri=uri)
    return rename(c)


def _synthetic(model: m.ProcessModel, goal: m.Goal, body: m.Construct | None) -> m.CompositeProcess:
    """A composite with the goal's parameters whose body is the remaining program."""
    original = model.process(goal.process)
    names = {p.name for p in model.processes.values()}
    name, n = f"{original.name}_rest", 1
    while name in names:
        n += 1
        name = f"{original.name}_rest{n}"
    return m.CompositeProcess(uri=f"{original.uri}-{name}", name=name,
                              parameters=original.parameters, body=body)


# ---------------------------------------------------------------- world ---
def current_world(world: m.World, program: pg.Program, failed: list[PlanStep]) -> m.World:
    """The world after the program's steps: robots where they drove to, facts as effects left them.

    A failed or refused step changes nothing (a failed drive leaves its robot
    where it was) except that a failure retracts the step's finished atom.
    """
    robots = {uri: replace(r, location=program.location(uri)) for uri, r in world.robots.items()}
    # robots' at-facts follow their travel (the timeline tracks it apart from the facts)
    facts = {f for f in program.facts if not _places(f, robots)}
    facts |= {m.Atom(AT, (m.Const(u), m.Const(r.location))) for u, r in robots.items() if r.location}
    for step in failed:
        atom = _finished_atom(program.model, step)
        if atom is not None and not _redone(atom, step, program):
            facts.discard(atom)
    return replace(world, robots=robots, facts=facts, things=_things(world.things, facts))


def _places(fact: m.Atom, individuals: dict) -> bool:
    """Whether `fact` is at(x, location) for one of `individuals`."""
    return fact.predicate == AT and len(fact.args) == 2 and str(fact.args[0].value) in individuals


def _things(things: dict[str, m.Thing], facts: set[m.Atom]) -> dict[str, m.Thing]:
    """Things whose location follows the at-facts (a picked-up drink is nowhere; encodings read the field)."""
    places: dict[str, list[str]] = {}
    for f in facts:
        if _places(f, things):
            places.setdefault(str(f.args[0].value), []).append(str(f.args[1].value))
    out = {}
    for uri, thing in things.items():
        here = sorted(places.get(uri, []))
        keep = thing.location in here or (thing.location is None and not here)
        out[uri] = thing if keep else replace(thing, location=here[0] if here else None)
    return out


def _finished_atom(model: m.ProcessModel, step: PlanStep) -> m.Atom | None:
    """The ground finished(process, inputs) atom a step would have set."""
    proc = model.processes.get(step.process)
    if not isinstance(proc, m.AtomicProcess):
        raise ModelError(step.process, "failed step of an unknown atomic process",
                         "report only steps of the model's atomic processes")
    env = step_env(proc, step)
    args = tuple(env.get(a, a) if isinstance(a, m.Var) else a for a in proc.finished_effect.atom.args)
    return None if any(isinstance(a, m.Var) for a in args) else m.Atom(m.FINISHED, args)


def _redone(atom: m.Atom, failed: PlanStep, program: pg.Program) -> bool:
    """Whether a succeeded step set `atom` again after the failure ended."""
    return any(s.end >= failed.end and _finished_atom(program.model, s) == atom
               for s in program.steps)
