"""Trans/final interpreter of OWL-S programs over timed steps (the seed's idea, in Python).

A configuration is a tree of nodes, what remains of the goal program, in
which every part knows the earliest time its steps may start (a `Mark`),
plus the variable bindings made so far. `trans` consumes one executed step
(steps arrive in start order) and returns every possible next configuration;
`final` says whether a configuration may stop here. A `Program` keeps all
alternative configurations at once (the NFA view of the search), so choices,
loop iterations and "which Perform was this" need no backtracking.

Conventions (see the report in DESIGN.md terms):
- a Split is complete as soon as it is entered (DESIGN: "completes once all
  are started", the flat encoding's "done immediately"), wherever it is: its
  successors are ordered after its predecessors only. So a construct is
  complete for its successors (`_complete`) once its own line is, apart from
  Split branches released inside it; those branches are hoisted into the
  enclosing part when it moves on (a Sequence's `detached` parts, beside an
  Any-Order's lock, out of a Split-Join's join) and must all still run
  before the goal is done (`_final`);
- a branch or loop condition is evaluated when the chosen part starts: at its
  first step's start, or at the time it is ready when it has no steps;
- conditional effects of a step are evaluated at its end, in the state just
  before its effects; deletes are applied before adds.
"""

from __future__ import annotations

import itertools
import logging
import math
import weakref
from bisect import bisect_right
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import TypeVar

from compiler import model as m
from compiler.errors import ModelError, OwlsError
from compiler.world import AT
from runtime.memo import by_identity
from runtime.plan import PlanStep
from runtime.timeline import State, Timeline, same_value

log = logging.getLogger(__name__)
T = TypeVar("T")

INSTANCE = "@@"  # separates a variable's id from the instance that renamed it
TAG_SEP = " "  # between an instance tag's parts: never in an IRI


class Bindings(frozenset):
    """(Var, Const) pairs: hashable and order-free, with their dict view made once and shared.

    Bindings grow to hundreds of pairs; a dict built anew for each test of
    each reading rehashed every variable (the validator's main cost at 8x30).
    """

    __slots__ = ("_map",)

    def __new__(cls, pairs: Iterable = (), mapping: dict | None = None) -> Bindings:
        self = super().__new__(cls, pairs)
        self._map = mapping
        return self

    def as_dict(self) -> dict:
        """The pairs as a dict (shared: do not change it)."""
        if self._map is None:
            self._map = dict(self)
        return self._map

    def extended(self, new: dict) -> Bindings:
        """These bindings plus `new` (whose keys are not bound here)."""
        merged = None
        if self._map is not None:  # copying a dict reuses its hashes
            merged = self._map.copy()
            merged.update(new)
        return Bindings(frozenset.union(self, new.items()), merged)


def as_dict(env: frozenset) -> dict:
    """Bindings (or any frozenset of pairs) as a dict; shared for Bindings, so do not change it."""
    return env.as_dict() if isinstance(env, Bindings) else dict(env)


class ProgressError(OwlsError):
    """Executed steps are not a legal execution of the program."""

    def __init__(self, reason: str, step: PlanStep | None = None):
        super().__init__(reason)
        self.reason, self.step = reason, step


def local(uri: str) -> str:
    """The local name of a URI (after '#' or the last '/')."""
    return uri.split(INSTANCE, 1)[0].rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def show(term: m.Term) -> str:
    """A term for messages, without instance suffixes."""
    return "?" + local(term.id) if isinstance(term, m.Var) else str(term)


# ------------------------------------------------------- substitution ----
def _subst_term(t: m.Term, f: Callable[[m.Var], m.Term]) -> m.Term:
    return f(t) if isinstance(t, m.Var) else t


def subst_condition(c: m.Condition, f: Callable[[m.Var], m.Term]) -> m.Condition:
    """Replace the variables of a condition by `f(var)`."""
    return m.map_terms(c, lambda t: _subst_term(t, f))


def subst_construct(c: m.Construct | None, f: Callable[[m.Var], m.Term]) -> m.Construct | None:
    """Replace the variables of a construct tree (Perform args, conditions) by `f(var)`."""
    if c is None:
        return None
    if isinstance(c, m.Perform):
        return replace(c, args=tuple((u, _subst_term(t, f)) for u, t in c.args))
    if isinstance(c, m.LIST_CONSTRUCTS):
        return replace(c, children=tuple(subst_construct(x, f) for x in c.children))
    if isinstance(c, m.IfThenElse):
        return replace(c, condition=subst_condition(c.condition, f),
                       then=subst_construct(c.then, f), orelse=subst_construct(c.orelse, f))
    return replace(c, condition=subst_condition(c.condition, f), body=subst_construct(c.body, f))


def instance_tag(outer: str, uri: str, consumed: int) -> str:
    """The tag of a composite run or loop iteration entered inside the instance `outer`."""
    return f"{outer}{TAG_SEP}{uri}{TAG_SEP}{consumed}"


def tag_uris(tag: str) -> tuple[str, ...]:
    """The construct URIs of the runs and iterations a tag names, outermost first."""
    return tuple(tag.split(TAG_SEP)[1::2])


def renamer(instance: str, only: Callable[[m.Var], bool] = lambda v: True) -> Callable:
    """A substitution giving variables (those `only` accepts) a per-instance id."""
    def f(v: m.Var) -> m.Term:
        return m.Var(f"{v.id}{INSTANCE}{instance}", v.type) if only(v) else v
    return f


def _condition_vars(c: m.Condition) -> set[str]:
    return {v.id for v in _condition_var_terms(c)}


def _condition_var_terms(c: m.Condition) -> set[m.Var]:
    if isinstance(c, m.Atom):
        return {a for a in c.args if isinstance(a, m.Var)}
    if isinstance(c, m.Compare):
        return {a for a in (c.left, c.right) if isinstance(a, m.Var)}
    if isinstance(c, m.Not):
        return _condition_var_terms(c.arg)
    return set().union(*(_condition_var_terms(a) for a in c.args))


@lru_cache(maxsize=4096)
def condition_vars(c: m.Condition) -> tuple[m.Var, ...]:
    """The variables of a condition, found once per condition (tests repeat the same few)."""
    return tuple(_condition_var_terms(c))


def own_vars(c: m.Construct) -> set[str]:
    """Ids of the variables a construct mentions itself (not in sub-constructs)."""
    if isinstance(c, m.Perform):
        return {t.id for _, t in c.args if isinstance(t, m.Var)}
    if isinstance(c, (m.IfThenElse, m.RepeatWhile, m.RepeatUntil)):
        return _condition_vars(c.condition)
    return set()


# ------------------------------------------------------------ statics ----
KIND_NAMES = {
    m.Perform: "Perform", m.Sequence: "Sequence", m.Split: "Split", m.SplitJoin: "Split-Join",
    m.Choice: "Choice", m.AnyOrder: "Any-Order", m.IfThenElse: "If-Then-Else",
    m.RepeatWhile: "Repeat-While", m.RepeatUntil: "Repeat-Until",
}


@dataclass(frozen=True, eq=False)
class Static:
    """What the interpreter precomputes from the model."""

    model: m.ProcessModel
    labels: dict[str, str] = field(default_factory=dict)  # construct URI -> "Sequence seq"
    loop_locals: dict[str, frozenset[str]] = field(default_factory=dict)  # loop URI -> var ids
    single_use: set[str] = field(default_factory=set)  # var ids that link nothing
    # (question number, facts, positions) -> holds: one test per distinct state (Ctx._question)
    verdicts: dict[tuple, bool] = field(default_factory=dict)
    questions: dict[tuple, int] = field(default_factory=dict)  # (condition, bindings), up to renaming -> id
    numbering: Iterator[int] = field(default_factory=itertools.count)  # question ids: never reused
    # steps consumed -> what enter() made of each node then: shared by every context of that count
    entries: dict[int, dict] = field(default_factory=dict)
    advanced: dict = field(default_factory=dict)  # (Seq id, what it hands on) -> (Seq, it moved on)
    reach: dict[str, frozenset[str]] = field(default_factory=dict)  # process -> atomics it may run
    performs: dict[int, tuple] = field(default_factory=dict)  # construct id -> (it, its atomics)
    output_uris: dict[str, frozenset[str]] = field(default_factory=dict)  # process -> its outputs
    types: dict[tuple, bool] = field(default_factory=dict)  # (type, value) -> type_ok
    runs: frozenset[str] = frozenset()  # URIs of the Performs of composite processes: they name runs

    def entered(self, consumed: int) -> dict:
        """The enter() results of contexts that have consumed `consumed` steps (a few counts kept)."""
        table = self.entries.get(consumed)
        if table is None:
            if len(self.entries) >= MAX_ENTRY_TABLES:
                del self.entries[next(iter(self.entries))]  # the oldest count
            table = self.entries[consumed] = {}
        return table

    def outputs(self, process: str) -> frozenset[str]:
        """The URIs of a process's output parameters, found once."""
        found = self.output_uris.get(process)
        if found is None:
            outputs = self.model.processes[process].outputs
            found = self.output_uris[process] = frozenset(p.uri for p in outputs)
        return found

    def type_ok(self, cls: str, value: m.Const) -> bool:
        """runtime.program.type_ok in this model's world, remembered per type and value."""
        key = (cls, value)
        verdict = self.types.get(key)
        if verdict is None:
            verdict = self.types[key] = type_ok(cls, value, self.model.world)
        return verdict

    def run_of_step(self, step: PlanStep) -> tuple[str, ...]:
        """The composite runs a step's path names and its Perform ((): no path)."""
        path = step.path
        return tuple(u for u in path[:-1] if u in self.runs) + path[-1:]

    def run_of_waiting(self, w: Waiting) -> tuple[str, ...]:
        """The composite runs a waiting Perform is part of and the Perform: a step path (kept in it)."""
        hit = w.__dict__.get("_run")
        if hit is None or hit[0] is not self:
            hit = (self, tuple(u for u in tag_uris(w.tag) if u in self.runs) + (w.perform.uri,))
            object.__setattr__(w, "_run", hit)
        return hit[1]

    def label(self, uri: str) -> str:
        """A construct for messages: "Sequence seq"."""
        return self.labels.get(uri, local(uri))

    def name(self, process_uri: str) -> str:
        """A process's local name for messages."""
        proc = self.model.processes.get(process_uri)
        return proc.name if proc is not None else local(process_uri)


def _loop_locals(body: m.Construct, params: set[str]) -> dict[str, frozenset[str]]:
    """For each loop of a body: the variables used only inside it (fresh per iteration)."""
    out = {}
    for loop in m.walk(body):
        if isinstance(loop, (m.RepeatWhile, m.RepeatUntil)):
            inner = {id(x) for x in m.walk(loop)}
            inside = set().union(*(own_vars(x) for x in m.walk(loop)))
            outside = set().union(*(own_vars(x) for x in m.walk(body) if id(x) not in inner))
            out[loop.uri] = frozenset(inside - outside - params)
    return out


def build_static(model: m.ProcessModel) -> Static:
    """Label every construct and find each loop's per-iteration variables."""
    runs = frozenset(c.uri for proc in model.composite if proc.body is not None
                     for c in m.walk(proc.body) if isinstance(c, m.Perform)
                     and isinstance(model.processes.get(c.process), m.CompositeProcess))
    static = Static(model, runs=runs)
    for proc in model.composite:
        if proc.body is None:
            continue
        for c in m.walk(proc.body):
            static.labels[c.uri] = f"{KIND_NAMES.get(type(c), type(c).__name__)} {local(c.uri)}"
        static.loop_locals.update(_loop_locals(proc.body, {p.uri for p in proc.parameters}))
        static.single_use.update(_single_use(model, proc))
    static.reach.update(_process_reach(model))
    return static


ANY_PROCESS = "*"  # in a reach set: the part may run anything (it performs an unknown process)
RELEASES = "|Split"  # in a reach set: the part may release Split branches (never a process URI)


def _process_reach(model: m.ProcessModel) -> dict[str, frozenset[str]]:
    """For every process, the processes running it may perform (itself and its callees, transitively).

    A process whose body (or a callee's) has a Split also reaches RELEASES.
    """
    direct: dict[str, set[str]] = {p.uri: {p.uri} for p in model.atomic}
    calls: dict[str, set[str]] = {}
    for proc in model.composite:
        parts = list(m.walk(proc.body)) if proc.body is not None else []
        called = {c.process for c in parts if isinstance(c, m.Perform)}
        splits = {RELEASES} if any(isinstance(c, m.Split) for c in parts) else set()
        direct[proc.uri] = {proc.uri} | splits | {u if u in model.processes else ANY_PROCESS for u in called}
        calls[proc.uri] = {u for u in called if isinstance(model.processes.get(u), m.CompositeProcess)}
    changed = True
    while changed:  # close over calls (recursive processes reach a fixed point)
        changed = False
        for uri, callees in calls.items():
            grown = direct[uri].union(*(direct[c] for c in callees))
            changed, direct[uri] = changed or grown != direct[uri], grown
    return {uri: frozenset(v) for uri, v in direct.items()}


def _single_use(model: m.ProcessModel, proc: m.CompositeProcess) -> set[str]:
    """Variables of a body used once, by an atomic Perform: they constrain no other step."""
    uses: dict[str, int] = {}
    atomic_uses: set[str] = set()
    for c in m.walk(proc.body):  # type: ignore[arg-type]
        terms = [t for _, t in c.args] if isinstance(c, m.Perform) else []
        ids = [t.id for t in terms if isinstance(t, m.Var)] or sorted(own_vars(c))
        for v in ids:
            uses[v] = uses.get(v, 0) + 1
        if isinstance(c, m.Perform) and isinstance(model.processes.get(c.process),
                                                   m.AtomicProcess):
            atomic_uses.update(ids)
    params = {p.uri for p in proc.parameters}
    return {v for v, n in uses.items() if n == 1 and v in atomic_uses and v not in params}


def symmetry_key(node: Node, static: Static) -> object:
    """A key equal for parts that behave alike from now on, made once per node.

    Two parallel branches with equal keys differ only in URIs, instance tags
    and variables that link nothing, so trying a step on the second one
    repeats the first.
    """
    return _cached(node, "_sym", static, lambda: _symmetry_key(node, static))


def _cached(node: Node, name: str, static: Static, compute: Callable[[], T]) -> T:
    """`compute()`, kept in the node itself (nodes are shared by readings) for this `static`."""
    hit = node.__dict__.get(name)
    if hit is not None and hit[0] is static:
        return hit[1]
    value = compute()
    object.__setattr__(node, name, (static, value))
    return value


def _symmetry_key(node: Node, static: Static) -> object:
    if isinstance(node, Pending):
        return ("Pending", _strip(node.construct, static), node.ready.t)
    if isinstance(node, Waiting):
        return ("Waiting", _strip(node.perform, static), node.ready.t)
    if isinstance(node, (Done, Empty)):
        return (type(node).__name__, end(node).t)
    if isinstance(node, Seq):
        return ("Seq", symmetry_key(node.current, static),
                tuple(_strip(c, static) for c, _ in node.rest),
                tuple(symmetry_key(d, static) for d in node.detached))
    if isinstance(node, Par):
        return ("Par", tuple(symmetry_key(b, static) for b in node.branches), node.ready.t)
    if isinstance(node, AnyOrd):
        current = symmetry_key(node.current, static) if node.current is not None else None
        return ("AnyOrd", current, tuple(_strip(c, static) for c in node.pending), node.lock.t)
    if isinstance(node, Guard):
        return ("Guard", node.condition, node.expect, symmetry_key(node.body, static), node.ready.t)
    return node


def _strip(c: m.Construct | None, static: Static) -> object:
    if c is None:
        return None
    if isinstance(c, m.Perform):
        return ("Perform", c.process, tuple(
            (u, "_" if isinstance(t, m.Var) and t.id.split(INSTANCE, 1)[0] in static.single_use
             else t) for u, t in c.args))
    if isinstance(c, m.LIST_CONSTRUCTS):
        return (type(c).__name__, tuple(_strip(x, static) for x in c.children))
    if isinstance(c, m.IfThenElse):
        return ("If", c.condition, _strip(c.then, static), _strip(c.orelse, static))
    return (type(c).__name__, c.uri, c.condition, _strip(c.body, static))  # loops keep their URI


# --------------------------------------------------------------- nodes ----
@dataclass(frozen=True)
class Mark:
    """A time before which a part may not start, and what set it."""

    t: int = 0
    step: str = ""  # the step whose end sets t, e.g. "Arbitrary_Action_1"
    via: str = ""  # the construct that orders after it, e.g. "Sequence seq"

    def because(self) -> str:
        """The mark for messages: "a1 (Sequence seq) ends at t=100"."""
        via = f" ({self.via})" if self.via else ""
        return f"{self.step}{via} ends at t={self.t}"


def later(*marks: Mark) -> Mark:
    """The latest mark (the first one on ties)."""
    best = marks[0]
    for mk in marks[1:]:
        best = mk if mk.t > best.t else best
    return best


def relabel(mark: Mark, via: str) -> Mark:
    """The same mark, now attributed to the construct `via` that imposes it."""
    return replace(mark, via=via) if mark.step else mark


class Node:
    """A part of the remaining program."""


@dataclass(frozen=True)
class Empty(Node):
    """Nothing left to do."""

    ready: Mark


@dataclass(frozen=True)
class Done(Node):
    """An executed atomic Perform."""

    end: Mark


@dataclass(frozen=True)
class Pending(Node):
    """A construct not entered yet (entering may branch, e.g. Choice)."""

    construct: m.Construct
    tag: str  # instance path, makes renamed variables unique
    ready: Mark


@dataclass(frozen=True)
class Waiting(Node):
    """An atomic Perform waiting for its step; `tag` names the composite runs it is part of."""

    perform: m.Perform
    ready: Mark
    tag: str = field(default="", compare=False)  # a label, not state: twin readings stay equal


@dataclass(frozen=True)
class Seq(Node):
    """A Sequence: the current child, the rest, and released Split branches."""

    uri: str
    current: Node
    rest: tuple[tuple[m.Construct, str], ...]  # (construct, tag)
    detached: tuple[Node, ...] = ()


@dataclass(frozen=True)
class Par(Node):
    """Split-Join (or a Split that nothing follows): all branches, any overlap."""

    uri: str
    branches: tuple[Node, ...]
    ready: Mark


@dataclass(frozen=True)
class AnyOrd(Node):
    """Any-Order: one child at a time, the rest pending."""

    uri: str
    current: Node | None
    pending: tuple[m.Construct, ...]
    tag: str
    lock: Mark  # the previous child's end


@dataclass(frozen=True)
class Guard(Node):
    """A part that may run only if `condition` evaluates to `expect` when it starts."""

    uri: str
    condition: m.Condition
    expect: bool
    body: Node
    ready: Mark


Config = tuple[Node, Bindings]
Held = tuple[Node, ...]  # the Split branches a complete part leaves running (hoisted when it moves on)


CACHES = ("_hash", "_sym", "_reach", "_entered", "_later", "_run")  # per-node memos in its __dict__


def _hash_once(cls: type) -> None:
    """Make a frozen node class compute its (deep) hash once: readings are deduplicated every step."""
    deep = cls.__hash__

    def cached(self: Node) -> int:
        h = self.__dict__.get("_hash")
        if h is None:
            h = deep(self)
            object.__setattr__(self, "_hash", h)
        return h

    def state(self: Node) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in CACHES}  # hashes differ per process

    cls.__hash__, cls.__getstate__ = cached, state  # type: ignore[method-assign]


for _cls in (Empty, Done, Pending, Waiting, Seq, Par, AnyOrd, Guard):
    _hash_once(_cls)


# ------------------------------------------------------------- context ----
Why = str | Callable[[], str]  # a diagnostic, or how to word it when it is reported


@dataclass
class Ctx:
    """What trans/final need besides the node: model facts, the clock of states, diagnostics."""

    static: Static
    timeline: Timeline
    consumed: int = 0  # steps consumed before the current one (names instances)
    misses: list[tuple[int, PlanStep | None, Why]] = field(default_factory=list)
    now: float = float("inf")  # start of the step being consumed; no later test can matter
    states: dict[float, State] = field(default_factory=dict)  # state_at is costly: once per time
    envs: dict[Bindings, dict] = field(default_factory=dict)  # bindings as dicts, built once
    befores: dict[tuple, bool] = field(default_factory=dict)  # holds_before_now, once per question
    turns: dict[tuple, list[float]] = field(default_factory=dict)  # see _turns
    silenced: Ctx | None = field(default=None, repr=False)  # silent(), made once
    viable: Callable[[Node, Bindings], bool] | None = None  # False: a part no later steps can finish
    run: tuple[str, ...] = ()  # set: the step runs only a Perform of these composite runs (progress by_run)

    def miss(self, step: PlanStep | None, why: Why, rank: int = 1) -> None:
        """Remember why a candidate did not fit; the first of the lowest rank is reported.

        `why` may be a function making the message: most misses are never
        reported (another reading takes the step), so they are worded on demand.
        """
        self.misses.append((rank, step, why))

    def first_miss(self, step: PlanStep | None) -> str | None:
        ranked = sorted((r, i) for i, (r, s, _) in enumerate(self.misses) if s == step)
        if not ranked:
            return None
        why = self.misses[ranked[0][1]][2]
        return why if isinstance(why, str) else why()

    def quiet(self) -> Ctx:
        """The same context with diagnostics of its own (read them with first_miss)."""
        return replace(self, misses=[], silenced=None)

    def silent(self) -> Ctx:
        """The same context, but diagnostics go nowhere (made once: finals ask it often)."""
        if self.silenced is None:
            self.silenced = replace(self, misses=_Discard(), silenced=None)
        return self.silenced

    def holds(self, cond: m.Condition, t: int, env: Bindings) -> bool:
        mine = self._own(cond, env)
        return self._holds_in(cond, mine, self._question(cond, frozenset(mine.items())), self.state_at(t))

    def _own(self, cond: m.Condition, env: Bindings) -> dict:
        """The bindings of the condition's own variables (the solver copies what it gets)."""
        bound = self.env(env)
        return {v: bound[v] for v in condition_vars(cond) if v in bound}

    def _question(self, cond: m.Condition, key: frozenset) -> tuple[int, bool]:
        """A number for the condition and its bindings `key`, the same for the same guard in every run
        of a composite (its variables are renamed per run), and whether it reads robot positions."""
        ids, canon = self.static.questions, _canonical(cond, key)
        number = ids.get(canon)
        if number is None:
            if len(ids) >= MAX_VERDICTS:
                ids.clear()  # a question asked again gets a new number: no verdict or turn is misread
            number = ids[canon] = next(self.static.numbering)
        return number, AT in predicates_of(cond)

    def _holds_in(self, cond: m.Condition, mine: dict, question: tuple[int, bool], state: State) -> bool:
        """Whether `cond` holds in `state`, remembered per question (_question) and state."""
        memo = self.static.verdicts
        full = (question[0], state.facts, state.positions if question[1] else None)
        verdict = memo.get(full)
        if verdict is None:
            if len(memo) >= MAX_VERDICTS:
                memo.clear()
            verdict = memo[full] = state.holds(cond, mine)
        return verdict

    def env(self, env: Bindings) -> dict:
        """The bindings as a dict (shared: do not change it); bindings grow to hundreds of pairs."""
        if isinstance(env, Bindings):
            return env.as_dict()
        out = self.envs.get(env)
        if out is None:
            out = self.envs[env] = dict(env)
        return out

    def state_at(self, t: float) -> State:
        """The timeline's state at `t`, remembered (the timeline must not grow meanwhile)."""
        state = self.states.get(t)
        if state is None:
            state = self.states[t] = self.timeline.state_at(t)
        return state

    def holds_before_now(self, cond: m.Condition, t: int, env: Bindings, expect: bool) -> bool:
        """Whether `cond` is `expect` at `t` or at some change of state after it, up to now.

        A test with nothing to start after it (an empty branch, a loop exit) may be
        made at any moment between becoming ready and the next step, as planners do.
        """
        mine = self._own(cond, env)
        key = frozenset(mine.items())
        question = (cond, t, key, expect)
        answer = self.befores.get(question)
        if answer is None:
            asked = self._question(cond, key)
            turns = self._turns(cond, mine, key, asked, expect)
            answer = self.befores[question] = bisect_right(turns, t) < len(turns) or \
                self._holds_in(cond, mine, asked, self.state_at(t)) == expect
        return answer

    def _turns(self, cond: m.Condition, mine: dict, key: frozenset, asked: tuple[int, bool],
               expect: bool) -> list[float]:
        """The changes up to now after which `cond` is `expect`, of those that can touch its atoms'
        facts; made once per question up to renaming (asked), as every guest's run tests its guard."""
        found = self.turns.get((asked, expect))
        if found is None:
            times = self.timeline.changes_touching(-math.inf, self.now, _bound_atoms(cond, key))
            found = self.turns[asked, expect] = [
                x for x in times if self._holds_in(cond, mine, asked, self.state_at(x)) == expect]
        return found

    def describe(self, step: PlanStep) -> str:
        """A step for messages: "a2 by PICO at t=50"."""
        by = f" by {local(step.robot)}" if step.robot else ""
        return f"{self.static.name(step.process)}{by} at t={step.start}"


@lru_cache(maxsize=65536)
def _bound_atoms(cond: m.Condition, bound: frozenset) -> frozenset[m.Atom]:
    """The condition's atoms with its bound variables filled in (its truth hangs on their facts)."""
    values = dict(bound)
    return frozenset(m.Atom(a.predicate, tuple(values.get(x, x) for x in a.args)) for a in m.atoms(cond))


@lru_cache(maxsize=4096)
def predicates_of(cond: m.Condition) -> frozenset[str]:
    """The predicates a condition reads (robot positions matter only to `at`)."""
    return frozenset(a.predicate for a in m.atoms(cond))


@lru_cache(maxsize=65536)
def _canonical(cond: m.Condition, bound: frozenset) -> tuple[m.Condition, frozenset]:
    """The condition and its bindings with the variables renamed in order of appearance: the same
    guard in every run of a composite (variables renamed per run) shares its verdicts."""
    names: dict[m.Var, m.Var] = {}

    def rename(term: m.Term) -> m.Term:
        return names.setdefault(term, m.Var(f"v{len(names)}", "")) if isinstance(term, m.Var) else term

    canon = m.map_terms(cond, rename)
    return canon, frozenset((names[v], c) for v, c in bound if v in names)


class _Discard(list):
    """A diagnostics list that keeps nothing."""

    def append(self, item: object) -> None:
        pass


MAX_VERDICTS = 200_000  # remembered condition tests per interpreter run before starting afresh
MAX_ENTRY_TABLES = 8  # step counts whose enter() results are kept (a replay goes back a few at most)
MAX_ENTRIES = 100_000  # enter() results kept for one step count
MAX_ADVANCED = 20_000  # Sequences whose next child is remembered

Seen = frozenset  # loop instances entered on the current recursion path
NOTHING_SEEN: Seen = frozenset()


# -------------------------------------------------------------- enter ----
def _enter_perform(p: Pending, ctx: Ctx) -> list[Node]:
    perform: m.Perform = p.construct  # type: ignore[assignment]
    proc = ctx.static.model.processes.get(perform.process)
    if proc is None:
        raise ModelError(perform.uri, f"performs unknown process {perform.process}",
                         "load the file that defines it")
    if isinstance(proc, m.AtomicProcess):
        return [Waiting(perform, p.ready, p.tag)]
    tag = instance_tag(p.tag, perform.uri, ctx.consumed)
    bound = {param.var: perform.arg(param.uri) for param in proc.parameters
             if param.uri in dict(perform.args)}
    fresh, alias = renamer(tag), output_aliases(proc)

    def f(v: m.Var) -> m.Term:
        v = alias.get(v, v)
        return bound.get(v, fresh(v))

    body = subst_construct(proc.body, f)
    inner: Node = Pending(body, tag, p.ready) if body is not None else Empty(p.ready)
    if proc.preconditions == m.TRUE:
        return [inner]
    return [Guard(perform.uri, subst_condition(proc.preconditions, f), True, inner, p.ready)]


def output_aliases(proc: m.CompositeProcess) -> dict[m.Var, m.Var]:
    """withOutput of unconditional results: the inner variable is the output parameter."""
    return {term: proc.parameter(uri).var for r in proc.results if r.condition == m.TRUE
            for uri, term in r.outputs if isinstance(term, m.Var)}


def _enter_sequence(p: Pending, ctx: Ctx) -> list[Node]:
    c: m.Sequence = p.construct  # type: ignore[assignment]
    return [Seq(c.uri, Empty(p.ready), tuple((x, p.tag) for x in c.children))]


def _enter_parallel(p: Pending, ctx: Ctx) -> list[Node]:
    kids = p.construct.children  # type: ignore[attr-defined]
    return [Par(p.construct.uri, tuple(Pending(x, p.tag, p.ready) for x in kids), p.ready)]


def _released(split: m.Split, tag: str, ready: Mark) -> Par:
    """A Split's branches, running from `ready` on, detached from what follows the Split."""
    return Par(split.uri, tuple(Pending(x, tag, ready) for x in split.children), ready)


def _enter_split(p: Pending, ctx: Ctx) -> list[Node]:
    """A Split is complete at once (a Sequence of nothing), its branches detached beside it."""
    return [Seq(p.construct.uri, Empty(p.ready), (), (_released(p.construct, p.tag, p.ready),))]  # type: ignore


def _enter_choice(p: Pending, ctx: Ctx) -> list[Node]:
    return [Pending(x, p.tag, p.ready) for x in p.construct.children]  # type: ignore[attr-defined]


def _enter_any_order(p: Pending, ctx: Ctx) -> list[Node]:
    """One child at a time; Split children released at once, beside the lock.

    A Split child takes no time and holds the lock for no time, so choosing it
    first is never worse than later: its branches (ready when the Any-Order is)
    run detached beside the other children, as in a Sequence. Successors of
    the Any-Order do not wait for them either: it becomes a Sequence of the
    locked rest alone, the Splits its detached parts.
    """
    c: m.AnyOrder = p.construct  # type: ignore[assignment]
    locked = tuple(x for x in c.children if not isinstance(x, m.Split))
    node = AnyOrd(c.uri, None, locked, p.tag, p.ready)
    if len(locked) == len(c.children):
        return [node]
    splits = tuple(_released(x, p.tag, p.ready) for x in c.children if isinstance(x, m.Split))
    return [Seq(c.uri, node, (), splits)]


def _branch(c: m.Construct | None, tag: str, ready: Mark) -> Node:
    return Pending(c, tag, ready) if c is not None else Empty(ready)


def _enter_if(p: Pending, ctx: Ctx) -> list[Node]:
    c: m.IfThenElse = p.construct  # type: ignore[assignment]
    return [Guard(c.uri, c.condition, True, _branch(c.then, p.tag, p.ready), p.ready),
            Guard(c.uri, c.condition, False, _branch(c.orelse, p.tag, p.ready), p.ready)]


def _iteration(p: Pending, ctx: Ctx) -> tuple[m.Construct | None, m.Condition, str]:
    """The loop body and condition with this iteration's own variables."""
    loop = p.construct
    tag = instance_tag(p.tag, loop.uri, ctx.consumed)
    locals_ = ctx.static.loop_locals.get(loop.uri, frozenset())
    f = renamer(tag, lambda v: v.id.split(INSTANCE, 1)[0] in locals_)
    return subst_construct(loop.body, f), subst_condition(loop.condition, f), tag  # type: ignore


def _enter_while(p: Pending, ctx: Ctx) -> list[Node]:
    body, cond, tag = _iteration(p, ctx)
    again = Seq(p.construct.uri, Empty(p.ready), ((body, tag), (p.construct, p.tag)))
    if body is None:
        again = Seq(p.construct.uri, Empty(p.ready), ((p.construct, p.tag),))
    return [Guard(p.construct.uri, cond, True, again, p.ready),
            Guard(p.construct.uri, cond, False, Empty(p.ready), p.ready)]


def _enter_until(p: Pending, ctx: Ctx) -> list[Node]:
    body, cond, tag = _iteration(p, ctx)
    test = m.IfThenElse(p.construct.uri, cond, None, p.construct)
    rest = ((body, tag), (test, p.tag)) if body is not None else ((test, p.tag),)
    return [Seq(p.construct.uri, Empty(p.ready), rest)]


_ENTER: dict[type, Callable[[Pending, Ctx], list[Node]]] = {
    m.Perform: _enter_perform, m.Sequence: _enter_sequence, m.Split: _enter_split,
    m.SplitJoin: _enter_parallel, m.Choice: _enter_choice, m.AnyOrder: _enter_any_order,
    m.IfThenElse: _enter_if, m.RepeatWhile: _enter_while, m.RepeatUntil: _enter_until,
}


def enter(p: Pending, ctx: Ctx, seen: Seen) -> tuple[list[Node], Seen]:
    """The nodes a pending construct may become; a loop re-entered without progress: none.

    Readings share their untouched parts, and the frontier and every candidate
    step's progress enter the same nodes again: the result depends only on the
    node's value and the step count, so it is kept per count for all contexts.
    """
    hit = p.__dict__.get("_entered")  # this very node entered before, at this count?
    if hit is not None and hit[0] is ctx.static and hit[1] == ctx.consumed and hit[2] == seen:
        return hit[3]
    key = (id(p.construct), p.tag, p.ready, seen)  # equal Pendings are made anew (Sequences advancing)
    table = ctx.static.entered(ctx.consumed)
    out = by_identity(table, key, p.construct, lambda: _enter(p, ctx, seen), MAX_ENTRIES)
    object.__setattr__(p, "_entered", (ctx.static, ctx.consumed, seen, out))
    return out


def _enter(p: Pending, ctx: Ctx, seen: Seen) -> tuple[list[Node], Seen]:
    if isinstance(p.construct, (m.RepeatWhile, m.RepeatUntil)):
        key = (p.construct.uri, p.tag, p.ready.t)
        if key in seen:  # an iteration without steps: looping again changes nothing
            return [], seen
        seen = seen | {key}
    kind = _ENTER.get(type(p.construct))
    if kind is None:
        raise ModelError(p.construct.uri, f"unknown control construct {type(p.construct).__name__}")
    return kind(p, ctx), seen


# ------------------------------------------------------ trans / final ----
def end(node: Node) -> Mark:
    """When the node's own steps absorbed so far end (the ready time if none), released Splits aside.

    This is when its successors may start once it is complete.
    """
    if isinstance(node, Done):
        return node.end
    if isinstance(node, Seq):
        return end(node.current)  # not its detached Split branches: successors do not wait for them
    if isinstance(node, Par):
        return later(node.ready, *(end(b) for b in node.branches))
    if isinstance(node, AnyOrd):
        return later(node.lock, end(node.current)) if node.current is not None else node.lock
    if isinstance(node, Guard):
        return end(node.body)
    return node.ready  # type: ignore[attr-defined]


def _unify_step(w: Waiting, step: PlanStep, env: Bindings, ctx: Ctx) -> Bindings | Callable[[], str]:
    """Bind the Perform's terms to the step's arguments, or say (on demand) why they do not fit."""
    values, old = dict(step.args), ctx.env(env)
    new: dict[m.Var, m.Const] = {}  # bindings this step adds; the rest are shared, not rehashed
    for uri, term in w.perform.args:
        value = values.get(uri)
        if value is None:
            if uri in ctx.static.outputs(w.perform.process):
                continue  # an output the planner did not report
            return lambda: f"lacks the argument {local(uri)}"
        if isinstance(term, m.Const):
            bound, known = term, term in old
        else:
            bound = old.get(term)
            known = bound is not None
            if bound is None:
                bound = new.get(term)
        if bound is not None and not same_value(bound, value):
            return lambda: f"has {local(uri)}={value}, but {show(term)} is {bound} ({local(w.perform.uri)})"
        if bound is None and not ctx.static.type_ok(term.type, value):  # type: ignore[union-attr]
            return lambda: f"has {local(uri)}={value}, which is not a {local(term.type)}"  # type: ignore
        if not known:
            new.setdefault(term, value)  # type: ignore[arg-type]  # constants too, as before
    if not new:
        return env
    return env.extended(new) if isinstance(env, Bindings) else Bindings(frozenset.union(env, new.items()))


def type_ok(cls: str, value: m.Const, world: m.World) -> bool:
    """Whether `value` may fill a parameter of type `cls` (xsd types take literals)."""
    if cls.startswith(m.XSD):
        return not value.is_individual
    if not value.is_individual:
        return False
    if cls == "http://www.w3.org/2002/07/owl#Thing":
        return True
    try:
        return cls in world.individual(str(value.value)).types
    except KeyError:
        return False


def _trans_waiting(w: Waiting, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    if step.process != w.perform.process:
        return []
    if step.start < w.ready.t:
        ctx.miss(step, lambda: f"{ctx.describe(step)} starts before {w.ready.because()}")
        return []
    if ctx.run and not _same_run(ctx.run, ctx.static.run_of_waiting(w)):
        return []  # another run's Perform: the step's path says whose it is
    bound = _unify_step(w, step, env, ctx)
    if callable(bound):
        ctx.miss(step, lambda: f"{ctx.describe(step)} {bound()}")  # type: ignore[operator]
        return []
    return [(Done(Mark(step.end, ctx.static.name(step.process))), bound)]


def _same_run(step_run: tuple[str, ...], waiting_run: tuple[str, ...]) -> bool:
    """Whether a step's path fits a waiting Perform: the same Perform, and the same runs when the
    path names any (a path of the Perform alone names none)."""
    if step_run[-1] != waiting_run[-1]:
        return False
    return len(step_run) == 1 or step_run == waiting_run


def _trans_pending(p: Pending, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    nodes, seen = enter(p, ctx, seen)
    return [c for n in nodes for c in _trans(n, env, step, ctx, seen)]


def _advances(node: Seq, env: Bindings, ctx: Ctx, seen: Seen) -> list[Seq]:
    """The Sequence moved on past its current child, once per way that child is complete now (a child
    that can release no Split: once if it is final), each made once per node and way.

    The child's unfinished Split branches join the Sequence's detached parts.
    """
    if not node.rest:
        return []
    return [by_identity(ctx.static.advanced, (id(node), held), node, lambda h=held: _advanced(node, ctx, h),
                        MAX_ADVANCED) for held in _complete(node.current, env, ctx, seen)]


def _advanced(node: Seq, ctx: Ctx, held: Held) -> Seq:
    """The Sequence's next child started where its current one ends (a Split is released at once),
    with the branches `held` that the current one leaves running."""
    (child, tag), rest = node.rest[0], node.rest[1:]
    ready = relabel(end(node.current), ctx.static.label(node.uri))
    detached = node.detached + held
    if isinstance(child, m.Split):
        return Seq(node.uri, Empty(ready), rest, detached + (_released(child, tag, ready),))
    return Seq(node.uri, Pending(child, tag, ready), rest, detached)


def _with_current(node: Seq, current: Node) -> Seq:
    """The Sequence with its current child moved on.

    A last child that became a Sequence of itself alone holding Split
    branches (an Any-Order that passed its lock on) is merged into this one:
    the same parts, without a new level per released Split.
    """
    if not node.rest and isinstance(current, Seq) and not current.rest and current.detached:
        return Seq(node.uri, current.current, (), node.detached + current.detached)
    return Seq(node.uri, current, node.rest, node.detached)


def _put(nodes: tuple[Node, ...], i: int, n: Node) -> tuple[Node, ...]:
    return nodes[:i] + (n,) + nodes[i + 1:]


def _trans_seq(node: Seq, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    out = [(_with_current(node, c), e) for c, e in _trans(node.current, env, step, ctx, seen)]
    for i, d in enumerate(node.detached):
        out += [(Seq(node.uri, node.current, node.rest, _put(node.detached, i, c)), e)
                for c, e in _trans(d, env, step, ctx, seen)]
    moved = _advances(node, env, ctx.silent(), seen)
    for nxt in moved:
        out += _trans(nxt, env, step, ctx, seen)  # may repeat a detached move: deduplicated later
    if node.rest and not moved and _performs_later(node, step.process, ctx.static):
        ctx.miss(step, lambda: _too_early(node, env, step, ctx, seen))
    viable = ctx.viable
    return out if viable is None else [(n, e) for n, e in out if viable(n, e)]


def _performs_later(node: Seq, process: str, static: Static) -> bool:
    """Whether a later child of the Sequence performs `process` directly."""
    return process in _cached(node, "_later", static, lambda: frozenset(
        x.process for c, _ in node.rest for x in m.walk(c) if isinstance(x, m.Perform)))


def _too_early(node: Seq, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> str:
    """Explain a step that belongs after the Sequence's unfinished current child."""
    probe = ctx.quiet()
    _complete(node.current, env, probe, seen)
    missing = probe.first_miss(None) or "it is unfinished"
    return f"{ctx.describe(step)} comes too early in {ctx.static.label(node.uri)}: {missing}"


def distinct(nodes: Iterable[Node], static: Static) -> Iterator[tuple[int, Node]]:
    """The nodes (with their index) that are not a symmetric copy of an earlier one."""
    keys: set[object] = set()
    for i, n in enumerate(nodes):
        key = symmetry_key(n, static)
        if key not in keys:
            keys.add(key)
            yield i, n


def _tried(nodes: Iterable[Node], ctx: Ctx) -> Iterable[tuple[int, Node]]:
    """The parts a step is tried on: symmetric copies are alike, unless the step names its run."""
    return enumerate(nodes) if len(ctx.run) > 1 else distinct(nodes, ctx.static)


def _trans_par(node: Par, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    return [(Par(node.uri, _put(node.branches, i, c), node.ready), e)
            for i, b in _tried(node.branches, ctx)
            for c, e in _trans(b, env, step, ctx, seen)]


def _trans_any_order(node: AnyOrd, env: Bindings, step: PlanStep, ctx: Ctx,
                     seen: Seen) -> list[Config]:
    """The current child takes the step, or, once it is complete, the next child starts with it.

    The lock passes on when the current child is complete apart from the
    Split branches it released; those keep running beside the Any-Order.
    """
    out: list[Config] = []
    lock, ways = node.lock, [()]
    if node.current is not None:
        out += [(AnyOrd(node.uri, c, node.pending, node.tag, node.lock), e)
                for c, e in _trans(node.current, env, step, ctx, seen)]
        ways = _complete(node.current, env, ctx.silent(), seen)
        if not ways:
            return out
        lock = relabel(later(node.lock, end(node.current)), ctx.static.label(node.uri))
    children = (Pending(c, node.tag, lock) for c in node.pending)
    instant = _instant(node.pending, node.tag, lock, env, ctx, seen)
    for i, child in _tried(children, ctx):
        moves = _trans(child, env, step, ctx, seen)
        for rest, dropped in (_rests(node.pending, i, instant) if moves else ()):
            for held in _unique(w + dropped for w in ways):
                out += [(_hold(node.uri, AnyOrd(node.uri, c, rest, node.tag, lock), held), e)
                        for c, e in moves]
    return out


def _hold(uri: str, node: Node, held: Held) -> Node:
    """`node` with the Split branches `held` running beside it: a Sequence of it alone, detached."""
    return Seq(uri, node, (), held) if held else node


MAX_INSTANT = 3  # instant children whose every subset is tried; beyond, all or one at a time


def _instant(pending: tuple[m.Construct, ...], tag: str, lock: Mark, env: Bindings, ctx: Ctx,
             seen: Seen) -> dict[int, list[Held]]:
    """Pending children that may be complete with no step at `lock`, with the ways each is.

    E.g. an If whose branch there is empty (leaving nothing), or a Sequence
    of only a Split (leaving its branches running).
    """
    ways = {j: _complete(Pending(c, tag, lock), env, ctx.silent(), seen) for j, c in enumerate(pending)}
    return {j: w for j, w in ways.items() if w}


def _rests(pending: tuple[m.Construct, ...], i: int,
           instant: dict[int, list[Held]]) -> list[tuple[tuple[m.Construct, ...], Held]]:
    """What stays pending once child `i` starts, with the Split branches left by those that did not stay.

    All others stay, or some ran instantly before it: an Any-Order runs one
    child at a time, so a child that needs no step at this moment (its
    condition read now) may have run, taking no time, just before child `i`
    starts; later its condition may read otherwise.
    """
    others = [j for j in instant if j != i]
    if len(others) <= MAX_INSTANT:
        drops = [set(d) for r in range(len(others) + 1) for d in itertools.combinations(others, r)]
    else:
        drops = [set(), set(others)] + [{j} for j in others]
    return [(tuple(c for j, c in enumerate(pending) if j != i and j not in d), held)
            for d in drops for held in _joined([instant[j] for j in sorted(d)])]


def _branch_words(g: Guard) -> str:
    return "its condition holds" if g.expect else "its condition does not hold"


def _trans_guard(g: Guard, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    out = _trans(g.body, env, step, ctx, seen)
    # read with what the first step binds: a branch's variables are the ones its steps use
    kept = [(c, e) for c, e in out if ctx.holds(g.condition, step.start, e) == g.expect]
    if out and not kept:
        branch = "the part run when " + _branch_words(g)
        ctx.miss(step, lambda: f"{ctx.describe(step)} is in {branch} ({ctx.static.label(g.uri)}), "
                               f"but at t={step.start} it {'does not' if g.expect else 'does'}")
    return kept  # the guard is discharged by the first step


def _trans_none(node: Node, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen) -> list[Config]:
    return []


_TRANS: dict[type, Callable[..., list[Config]]] = {
    Empty: _trans_none, Done: _trans_none, Waiting: _trans_waiting, Pending: _trans_pending,
    Seq: _trans_seq, Par: _trans_par, AnyOrd: _trans_any_order, Guard: _trans_guard,
}


def _trans(node: Node, env: Bindings, step: PlanStep, ctx: Ctx, seen: Seen = NOTHING_SEEN) -> list[Config]:
    """Every configuration the node can be in after consuming `step`."""
    hit = node.__dict__.get("_reach")  # _node_reach, inlined: this runs millions of times
    reach = hit[1] if hit is not None and hit[0] is ctx.static else _node_reach(node, ctx.static)
    if step.process not in reach and ANY_PROCESS not in reach:
        return []  # nothing in it runs this process: no move and nothing to explain
    return _TRANS[type(node)](node, env, step, ctx, seen)


MAX_PERFORMS = 200_000  # constructs whose reach is remembered (nodes keep their own)


def _construct_reach(c: m.Construct, static: Static) -> frozenset[str]:
    """The atomic processes a construct may execute (unknown constructs: anything), once per object.

    RELEASES in it: the construct may release Split branches.
    """
    def compute() -> frozenset[str]:
        out: set[str] = set()
        for x in m.walk(c):
            if type(x) not in _ENTER:
                out.add(ANY_PROCESS)
            elif isinstance(x, m.Split):
                out.add(RELEASES)
            elif isinstance(x, m.Perform):
                out |= static.reach.get(x.process, {ANY_PROCESS})
        return frozenset(out)
    return by_identity(static.performs, id(c), c, compute, MAX_PERFORMS)


def _parts_reach(nodes: Iterable[Node], constructs: Iterable[m.Construct],
                 static: Static) -> frozenset[str]:
    return frozenset().union(*(_node_reach(n, static) for n in nodes),
                             *(_construct_reach(c, static) for c in constructs))


def _seq_reach(node: Seq, static: Static) -> frozenset[str]:
    """A Sequence's parts' reach; with detached parts it holds released Split branches (RELEASES)."""
    parts = _parts_reach((node.current, *node.detached), (c for c, _ in node.rest), static)
    return (parts | {RELEASES}) if node.detached else parts


_NODE_REACH: dict[type, Callable[[Node, Static], frozenset[str]]] = {
    Empty: lambda n, s: frozenset(), Done: lambda n, s: frozenset(),
    Waiting: lambda n, s: frozenset({n.perform.process}),  # type: ignore[attr-defined]
    Pending: lambda n, s: _construct_reach(n.construct, s),  # type: ignore[attr-defined]
    Seq: _seq_reach,  # type: ignore[dict-item]
    Par: lambda n, s: _parts_reach(n.branches, (), s),  # type: ignore[attr-defined]
    AnyOrd: lambda n, s: _parts_reach((n.current,) if n.current is not None else (),  # type: ignore
                                      n.pending, s),  # type: ignore[attr-defined]
    Guard: lambda n, s: _node_reach(n.body, s),  # type: ignore[attr-defined]
}


def _node_reach(node: Node, static: Static) -> frozenset[str]:
    """The atomic processes a node may still execute, remembered per node."""
    return _cached(node, "_reach", static, lambda: _NODE_REACH[type(node)](node, static))


def _releases(node: Node, static: Static) -> bool:
    """Whether the node may be complete for its successors while Split branches of it still run."""
    reach = _node_reach(node, static)
    return RELEASES in reach or ANY_PROCESS in reach


def _final_waiting(w: Waiting, env: Bindings, ctx: Ctx, seen: Seen) -> bool:
    ctx.miss(None, lambda: f"{ctx.static.label(w.perform.uri)} ({ctx.static.name(w.perform.process)}) "
                           f"has not been executed")
    return False


def _final_pending(p: Pending, env: Bindings, ctx: Ctx, seen: Seen) -> bool:
    nodes, seen = enter(p, ctx, seen)
    return any(_final(n, env, ctx, seen) for n in nodes)


def _final_seq(node: Seq, env: Bindings, ctx: Ctx, seen: Seen) -> bool:
    if node.rest:  # moving on hoists what the current child leaves running: the rest's final sees it
        return any(_final(nxt, env, ctx, seen) for nxt in _advances(node, env, ctx, seen))
    return _final(node.current, env, ctx, seen) and all(_final(d, env, ctx, seen) for d in node.detached)


def _final_any_order(node: AnyOrd, env: Bindings, ctx: Ctx, seen: Seen) -> bool:
    if node.current is not None and not _final(node.current, env, ctx, seen):
        return False
    lock = end(node)
    return all(_final(Pending(c, node.tag, lock), env, ctx, seen) for c in node.pending)


def _final_guard(g: Guard, env: Bindings, ctx: Ctx, seen: Seen) -> bool:
    if ctx.holds_before_now(g.condition, g.ready.t, env, g.expect):
        return _final(g.body, env, ctx, seen)
    if _final(g.body, env, ctx.silent(), seen):  # the guard alone stops it: say so first
        _guard_shut(g, ctx)
    return False


def _guard_shut(g: Guard, ctx: Ctx) -> None:
    """Report that only the guard's condition keeps the part from ending now."""
    ctx.miss(None, lambda: f"{ctx.static.label(g.uri)} cannot end at t={g.ready.t}: its condition "
                           f"{'does not hold' if g.expect else 'holds'} there, so more steps "
                           f"must follow", rank=0)


_FINAL: dict[type, Callable[..., bool]] = {
    Empty: lambda *a: True, Done: lambda *a: True, Waiting: _final_waiting,
    Pending: _final_pending, Seq: _final_seq, AnyOrd: _final_any_order, Guard: _final_guard,
    Par: lambda n, env, ctx, seen: all(_final(b, env, ctx, seen) for b in n.branches),
}


def _final(node: Node, env: Bindings, ctx: Ctx, seen: Seen = NOTHING_SEEN) -> bool:
    """Whether the node may stop here (every required part done, released Split branches too)."""
    return _FINAL[type(node)](node, env, ctx, seen)


# ------------------------------------------------------------ complete ----
MAX_WAYS = 64  # ways of being complete kept per part (each is a reading of its conditions)


def _complete(node: Node, env: Bindings, ctx: Ctx, seen: Seen = NOTHING_SEEN) -> list[Held]:
    """Every way the node may be complete for its successors now, each with the Split branches it leaves.

    No way (an empty list): it is not complete. A part that can release no
    Split is complete just when it is final, and leaves nothing (the fast
    common case).
    """
    if not _releases(node, ctx.static):
        return [()] if _final(node, env, ctx, seen) else []
    return _COMPLETE[type(node)](node, env, ctx, seen)


def _unique(ways: Iterable[Held]) -> list[Held]:
    """The ways without repeats, in order, at most MAX_WAYS of them."""
    return list(itertools.islice(dict.fromkeys(ways), MAX_WAYS))


def _joined(parts: list[list[Held]]) -> list[Held]:
    """The ways several parts are complete together: one way of each, their branches together."""
    return _unique(tuple(itertools.chain.from_iterable(combo)) for combo in itertools.product(*parts))


def _complete_pending(p: Pending, env: Bindings, ctx: Ctx, seen: Seen) -> list[Held]:
    nodes, seen = enter(p, ctx, seen)
    return _unique(w for n in nodes for w in _complete(n, env, ctx, seen))


def _complete_seq(node: Seq, env: Bindings, ctx: Ctx, seen: Seen) -> list[Held]:
    if node.rest:
        return _unique(w for nxt in _advances(node, env, ctx, seen) for w in _complete(nxt, env, ctx, seen))
    return [node.detached + w for w in _complete(node.current, env, ctx, seen)]


def _complete_all(parts: Iterable[Node], env: Bindings, ctx: Ctx, seen: Seen) -> list[Held]:
    """The ways all `parts` are complete together (none as soon as one is not)."""
    ways = []
    for part in parts:
        found = _complete(part, env, ctx, seen)
        if not found:
            return []
        ways.append(found)
    return _joined(ways)


def _complete_any_order(node: AnyOrd, env: Bindings, ctx: Ctx, seen: Seen) -> list[Held]:
    current = (node.current,) if node.current is not None else ()
    lock = end(node)
    rest = (Pending(c, node.tag, lock) for c in node.pending)  # each instantly, at the lock
    return _complete_all(itertools.chain(current, rest), env, ctx, seen)


def _complete_guard(g: Guard, env: Bindings, ctx: Ctx, seen: Seen) -> list[Held]:
    if ctx.holds_before_now(g.condition, g.ready.t, env, g.expect):
        return _complete(g.body, env, ctx, seen)
    if _complete(g.body, env, ctx.silent(), seen):
        _guard_shut(g, ctx)
    return []


_COMPLETE: dict[type, Callable[..., list[Held]]] = {  # the parts that may release Splits
    Pending: _complete_pending, Seq: _complete_seq, AnyOrd: _complete_any_order, Guard: _complete_guard,
    Par: lambda n, env, ctx, seen: _complete_all(n.branches, env, ctx, seen),
}


# ------------------------------------------------------------ frontier ----
def _frontier(node: Node, env: Bindings, ctx: Ctx, now: int, seen: Seen) -> Iterator[Waiting]:
    """Atomic Performs the node could execute next (conditions read at `now`)."""
    if isinstance(node, Waiting):
        yield node
    elif isinstance(node, Pending):
        nodes, seen = enter(node, ctx, seen)
        for n in nodes:
            yield from _frontier(n, env, ctx, now, seen)
    elif isinstance(node, Guard):
        if ctx.holds(node.condition, max(now, node.ready.t), env) == node.expect:
            yield from _frontier(node.body, env, ctx, now, seen)
    else:
        for part in frontier_parts(node, env, ctx, seen):
            yield from _frontier(part, env, ctx, now, seen)


def frontier_parts(node: Node, env: Bindings, ctx: Ctx, seen: Seen) -> list[Node]:
    """The parts of a Seq, Par or Any-Order that may hold its next steps (none for other nodes).

    Shared with runtime.greedy_frontier, whose walk must find the same steps.
    """
    if isinstance(node, Par):
        return list(node.branches)
    if isinstance(node, Seq):
        return [node.current, *node.detached, *_advances(node, env, ctx, seen)]
    if isinstance(node, AnyOrd):
        parts = [node.current] if node.current is not None else []
        if node.current is None or _complete(node.current, env, ctx, seen):
            parts += [Pending(c, node.tag, end(node)) for c in node.pending]
        return parts
    return []


# ------------------------------------------------------------- program ----
@dataclass(frozen=True, eq=False)
class Program:
    """The goal program after some executed steps: every possible configuration, and the steps."""

    static: Static
    goal: m.Goal
    configs: tuple[Config, ...]
    steps: tuple[PlanStep, ...] = ()

    def __post_init__(self) -> None:
        known = _known_timeline(self.static.model, self.steps)  # e.g. a copy made by replace()
        if known is not None:
            object.__setattr__(self, "_timeline", known)

    @property
    def model(self) -> m.ProcessModel:
        return self.static.model

    def timeline(self) -> Timeline:
        """The world over time after the steps, built once (timelines never change)."""
        built = self.__dict__.get("_timeline")
        if built is None:
            built = _remember_timeline(self.model, self.steps, Timeline(self.model, self.steps))
            object.__setattr__(self, "_timeline", built)
        return built

    @property
    def now(self) -> int:
        """When the last executed step ended."""
        return max((s.end for s in self.steps), default=0)

    @property
    def facts(self) -> frozenset[m.Atom]:
        """The state after every executed step."""
        return self.timeline().state_at(float("inf")).facts

    def location(self, robot: str) -> str | None:
        """Where a robot stands after the executed steps."""
        return self.timeline().location_at(robot, float("inf"))

    @property
    def bindings(self) -> dict[m.Var, m.Const]:
        """Bindings every configuration agrees on (instance-renamed variables included)."""
        common = set.intersection(*(set(env) for _, env in self.configs)) if self.configs else set()
        return dict(common)


# (model id, steps id) -> the timeline of those steps; an entry lives as long as some program holds it
_TIMELINES: weakref.WeakValueDictionary = weakref.WeakValueDictionary()


def _known_timeline(model: m.ProcessModel, steps: tuple[PlanStep, ...]) -> Timeline | None:
    """The timeline already built for exactly these steps of this model, if one is alive."""
    found = _TIMELINES.get((id(model), id(steps)))
    if found is None or found.source is not steps or found.source_model is not model:
        return None
    return found


def _remember_timeline(model: m.ProcessModel, steps: tuple[PlanStep, ...], timeline: Timeline) -> Timeline:
    """Register the timeline of `steps` (it keeps them alive, so their id stays theirs)."""
    timeline.source, timeline.source_model = steps, model  # type: ignore[attr-defined]
    _TIMELINES[(id(model), id(steps))] = timeline
    return timeline


def _goal_perform(model: m.ProcessModel, goal: m.Goal) -> m.Perform:
    """A Perform of the goal process, inputs bound as the goal says, the rest fresh."""
    proc = model.processes.get(goal.process)
    if proc is None:
        raise ModelError(goal.process, "is not a process of the model", "check the goal")
    given = dict(goal.inputs)
    unknown = set(given) - {p.uri for p in proc.parameters}
    if unknown:
        raise ModelError(goal.process, f"has no parameter {sorted(unknown)[0]}",
                         "bind only the goal process's inputs")
    args = tuple((p.uri, given.get(p.uri, m.Var(p.uri + INSTANCE + "goal", p.type)))
                 for p in proc.parameters)
    return m.Perform(goal.process, process=goal.process, args=args)


def initial_program(model: m.ProcessModel, goal: m.Goal) -> Program:
    """The goal program before any step."""
    static = build_static(model)
    static.labels.setdefault(goal.process, f"Perform {static.name(goal.process)}")
    root = Pending(_goal_perform(model, goal), "goal", Mark())
    return Program(static, goal, ((root, Bindings()),))


def _stuck(ctx: Ctx, step: PlanStep) -> str:
    why = ctx.first_miss(step)
    return why or f"{ctx.describe(step)} matches no remaining Perform of the goal program"


def step_order(step: PlanStep) -> tuple[int, int, str]:
    """The order in which steps are consumed: by start, then end, then process."""
    return step.start, step.end, step.process


Keep = Callable[[tuple[Config, ...], int], tuple[Config, ...]]  # readings after step i -> kept


def progress(program: Program, executed: list[PlanStep], keep: Keep | None = None,
             by_run: bool = False, loose: bool = False) -> Program:
    """The remaining program after `executed` (sorted by start); raise ProgressError if illegal.

    `keep` may drop readings after each step (given the step's index in
    consumption order), e.g. runtime.lookahead's for a plan known in full.
    If it has a `viable(node, env, i)` method too, parts of readings are
    judged as the step is consumed (a Sequence that moved): a reading whose
    part is not viable is dropped before the rest of it is built.
    With `by_run` a step whose path names composite runs is read only as the
    Perform of those runs (a replay that commits to the plan's reading); the
    legal readings are a subset, so a failure proves nothing. With `loose` too,
    a step that no reading can take as its runs' is read as any Perform instead:
    a path can be stale (a local-search plan at 8x30 had a DriveTo on guest_4's
    run start before guest_4's order ended; it served another guest's run).
    """
    steps = sorted(executed, key=step_order)
    after = program.steps + tuple(steps)
    timeline = _remember_timeline(program.model, after, program.timeline().extended(steps))
    states: dict[float, State] = {}
    configs = program.configs
    early = getattr(keep, "viable", None)
    for i, step in enumerate(steps):
        run = program.static.run_of_step(step) if by_run else ()
        for runs in (run, ()) if run and loose else (run,):
            ctx = Ctx(program.static, timeline, len(program.steps) + i, now=step.start, states=states,
                      viable=(lambda n, e, i=i: early(n, e, i)) if early is not None else None, run=runs)
            following = dict.fromkeys(c for node, env in configs for c in _trans(node, env, step, ctx))
            if following:
                break
        if not following:
            raise ProgressError(_stuck(ctx, step), step)
        configs = keep(tuple(following), i) if keep is not None else tuple(following)
    log.debug("%d steps progressed, %d configurations", len(steps), len(configs))
    return replace(program, configs=configs, steps=after)


def is_final(program: Program) -> tuple[bool, str]:
    """Whether the program may stop now, and if not, why (the first unmet part)."""
    ctx = Ctx(program.static, program.timeline(), consumed=len(program.steps))
    if any(_final(node, env, ctx) for node, env in program.configs):
        return True, ""
    why = ctx.first_miss(None) or "no configuration can end"
    return False, f"the goal program is unfinished: {why}"


def next_performs(program: Program) -> set[str]:
    """URIs of the atomic Performs that could be executed next."""
    ctx = Ctx(program.static, program.timeline(), consumed=len(program.steps))
    return {w.perform.uri for node, env in program.configs
            for w in _frontier(node, env, ctx, program.now, NOTHING_SEEN)}


def final(program: Program) -> bool:
    """Whether the program may stop here."""
    return is_final(program)[0]
