"""Read-only questions about the model that every encoding asks first."""

from __future__ import annotations

from collections import Counter

from compiler import model as m
from compiler.encodings.conditions import condition_vars, uses_finished_any
from compiler.errors import ModelError

COND_CONSTRUCTS = (m.IfThenElse, m.RepeatWhile, m.RepeatUntil)


def goal_process(model: m.ProcessModel, goal: m.Goal) -> m.AtomicProcess | m.CompositeProcess:
    if goal.process not in model.processes:
        raise ModelError(goal.process, "goal process is not in the model",
                         "pass the URI or local name of a loaded process")
    return model.process(goal.process)


def performed(proc: m.Process) -> list[str]:
    """URIs of the processes a composite performs directly."""
    if not isinstance(proc, m.CompositeProcess) or proc.body is None:
        return []
    return [c.process for c in m.walk(proc.body) if isinstance(c, m.Perform)]


def reachable(model: m.ProcessModel, root: str) -> list[m.AtomicProcess | m.CompositeProcess]:
    """Processes reachable from `root` through Performs, in discovery order."""
    seen: dict[str, m.AtomicProcess | m.CompositeProcess] = {}
    todo = [root]
    while todo:
        uri = todo.pop(0)
        if uri in seen:
            continue
        if uri not in model.processes:
            raise ModelError(uri, "is performed but not defined", "load the file that defines it")
        seen[uri] = model.process(uri)
        todo += performed(seen[uri])
    return list(seen.values())


def conditions(procs: list[m.AtomicProcess | m.CompositeProcess]) -> list[m.Condition]:
    """Every condition of these processes: preconditions, result and construct tests."""
    out: list[m.Condition] = []
    for p in procs:
        out.append(p.preconditions)
        out += [r.condition for r in p.results]
        if isinstance(p, m.CompositeProcess) and p.body is not None:
            out += [c.condition for c in m.walk(p.body) if isinstance(c, COND_CONSTRUCTS)]
    return out


def finished_any_needed(procs: list[m.AtomicProcess | m.CompositeProcess]) -> set[str]:
    return set().union(*(uses_finished_any(c) for c in conditions(procs)))


def construct_vars(c: m.Construct) -> list[m.Var]:
    """Variables a single construct mentions itself (Perform arguments, tests)."""
    if isinstance(c, m.Perform):
        return [t for _, t in c.args if isinstance(t, m.Var)]
    if isinstance(c, COND_CONSTRUCTS):
        return condition_vars(c.condition)
    return []


def occurrences(c: m.Construct) -> Counter[m.Var]:
    """How often each variable occurs in the subtree of `c`."""
    counts: Counter[m.Var] = Counter()
    for node in m.walk(c):
        counts.update(construct_vars(node))
    return counts


def interface_vars(node: m.Construct, total: Counter[m.Var], fixed: set[str]) -> list[m.Var]:
    """Variables of `node`'s subtree also used outside it, or bound from outside (`fixed`)."""
    inside = occurrences(node)
    return [v for v in inside if v.id in fixed or total[v] > inside[v]]


def instances(model: m.ProcessModel, root: str, cap: int) -> dict[str, int]:
    """How often each reachable process runs in one run of `root` (loops once; at most `cap`).

    Counts flow along Performs in topological order; processes on a cycle
    (recursive composites) get `cap`.
    """
    edges = {p.uri: performed(p) for p in reachable(model, root)}
    waiting = Counter(c for kids in edges.values() for c in kids)
    counts, ready = Counter({root: 1}), [u for u in edges if waiting[u] == 0]
    while ready:
        u = ready.pop()
        for c in edges[u]:
            counts[c] = min(cap, counts[c] + counts[u])
            waiting[c] -= 1
            if waiting[c] == 0:
                ready.append(c)
    return {u: counts[u] if waiting[u] <= 0 else cap for u in edges}


def any_order_owners(model: m.ProcessModel) -> dict[str, str]:
    """Any-Order construct URI -> URI of the composite whose body holds it."""
    return {c.uri: p.uri for p in model.composite if p.body is not None
            for c in m.walk(p.body) if isinstance(c, m.AnyOrder)}


def output_bindings(proc: m.CompositeProcess) -> list[tuple[m.Parameter, m.Term]]:
    """withOutput of a composite's unconditional results: output parameter <- inner term."""
    return [(proc.parameter(uri), term) for r in proc.results if r.condition == m.TRUE
            for uri, term in r.outputs]
