"""Candidate next steps for the constructive planner: bindings read off the preconditions.

The baseline (runtime.baseline_steps) tries the product of every value of
every open input and schedules each; here the positive conjuncts of a
process's precondition are solved in the states the step could start in, so
only bindings that can hold are scheduled (a PickUp is offered for the drinks
that stand where it drives, not for all drinks times all places). Each
candidate remembers the configuration and the Perform it came from, so the
search can commit to that reading of the step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime.baseline_steps import Held, Placed, Scheduler, acting_robot, assignments, choose
from runtime.deadends import positive_conjuncts
from runtime.greedy_frontier import Entered, frontier
from runtime.greedy_needs import robot_needs
from runtime.greedy_twins import Classer, Twins, pins
from runtime.plan import PlanStep
from runtime.program import INSTANCE, Config, Program, Waiting
from runtime.timeline import State, Timeline, solutions
from runtime.validate import Demand, demands

Env = dict[m.Var, m.Const]
MAX_FOUND = 4096  # answers `Grounder.candidates` keeps (one state's facts each)
MAX_DRAFTS = 200_000  # steps `QuickScheduler.draft` keeps
Classes = Callable[[int], Classer]  # time -> twin class of a value then
THING = "http://www.w3.org/2002/07/owl#Thing"


@dataclass(frozen=True)
class Option:
    """One schedulable next step: the step, the resources it takes, and whose Perform it is."""

    step: PlanStep
    items: tuple[str, ...]
    config: Config
    waiting: Waiting
    env: Env
    entered: Entered = ()  # parts the frontier entered to reach the Perform (runtime.greedy_frontier)


@dataclass(frozen=True)
class QuickScheduler(Scheduler):
    """The baseline's Scheduler with each step's resource demands computed once per search."""

    known: dict[tuple, list[Demand]] = field(default_factory=dict)
    memo: dict[tuple, Placed | None] = field(default_factory=dict)  # (time, process, args) -> placed
    busy: dict[tuple[int, int], frozenset[str]] = field(default_factory=dict)  # see `held_over`
    drafts: dict[tuple, tuple] = field(default_factory=dict)  # see `draft`: pass one dict to all nodes
    placing: dict[str, bool] = field(default_factory=dict)  # see `place_key`: one for all nodes too

    def at(self, t: int, proc: m.AtomicProcess, args: dict[str, m.Const], robot: str | None,
           perform: str) -> Placed | None:
        """Scheduler._at once per time, process and arguments (twin Performs ask alike); "" robot: None."""
        if robot == "":
            return None
        key = (t, proc.uri, tuple(args.items()))
        if key not in self.memo:
            draft = None if self.blocked(t, proc, key[2], robot) else self.draft(t, proc, key[2], robot)
            items = self.assign(draft) if draft is not None else None
            self.memo[key] = (draft, items) if items is not None else None
        hit = self.memo[key]
        if hit is None:
            return None
        step = hit[0]  # a copy with the Perform's path (dataclasses.replace is slow, this runs a lot)
        return PlanStep(step.start, step.duration, step.process, step.args, step.robot, (perform,)), hit[1]

    def blocked(self, t: int, proc: m.AtomicProcess, args: tuple, robot: str | None) -> bool:
        """Whether every item some demand of the step could take is held across `t` (so `assign` fails).

        The cheap test first: a robot still driving is busy at the other robots'
        ends, where the search asks again for all its steps.
        """
        key = (proc.uri, args)
        if key not in self.known:
            self.known[key] = demands(PlanStep(t, 0, proc.uri, args, robot, ()), self.model)
        busy = self.held_over(t, t)
        return bool(busy) and any(all(r in busy for r in need.options) for need in self.known[key])

    def draft(self, t: int, proc: m.AtomicProcess, args: tuple, robot: str | None) -> PlanStep | None:
        """`Scheduler.timed`, remembered across search nodes.

        It depends only on the state at `t` (its facts, and its positions if the preconditions name
        places: `place_key`; one object per content in a search, runtime.greedy_timeline) and, for a
        drive, on where the robot starts; the search asks again at every node for the Performs that
        wait, in states the last step left alone.
        """
        state = self.state(t)
        where = place_key(proc, state, self.placing)
        drives = robot is not None and proc.duration.travel_to is not None
        origin = self.timeline.location_at(robot, t) if drives else None  # type: ignore[arg-type]
        key = (t, proc.uri, args, id(state.facts), id(where), origin)
        hit = self.drafts.get(key)
        if hit is not None and hit[0] is state.facts and hit[1] is where:
            return hit[2]
        step = self.timed(t, proc, args, robot, ())
        if len(self.drafts) > MAX_DRAFTS:
            self.drafts.clear()
        self.drafts[key] = (state.facts, where, step)
        return step

    def held_over(self, start: int, end: int) -> frozenset[str]:
        """`Scheduler.overlapping`, once per span (steps ask alike)."""
        key = (start, end)
        if key not in self.busy:
            self.busy[key] = self.overlapping(start, end)
        return self.busy[key]

    def assign(self, step: PlanStep) -> tuple[str, ...] | None:
        """Free resources for each of the step's demands (as Scheduler.assign)."""
        key = (step.process, step.args)
        if key not in self.known:
            self.known[key] = demands(step, self.model)
        return choose(self.known[key], self.held_over(step.start, step.end))




def place_key(proc: m.AtomicProcess, state: State, table: dict[str, bool]) -> frozenset[m.Atom] | None:
    """What of a state's robot positions the process's preconditions can read: all of them if they
    name a place (op:at), else nothing (a PickUp's answers then hold however the others drive).

    `table` remembers per process whether they do.
    """
    names = table.get(proc.uri)
    if names is None:
        names = table[proc.uri] = any(a.predicate == AT for a in m.atoms(proc.preconditions))
    return state.positions if names else None


def _param_env(proc: m.AtomicProcess, w: Waiting, env: Env) -> Env:
    """The process's parameter variables bound to what the Perform and its configuration fix."""
    out: Env = {}
    for uri, term in w.perform.args:
        value = env.get(term) if isinstance(term, m.Var) else term
        if value is not None:
            out[proc.parameter(uri).var] = value
    return out


@dataclass
class Grounder:
    """Fills a Perform's arguments fast: types and value pools are looked up once per model."""

    model: m.ProcessModel
    types: dict[str, frozenset[str]] = field(init=False)
    pools: dict[tuple[str, str, str], list[m.Const] | None] = field(default_factory=dict)
    robot_needs: dict[str, frozenset[str]] = field(init=False)  # composite parameter -> hardware
    needs: dict[str, m.Condition] = field(default_factory=dict)  # process URI -> positive conjuncts
    demands: dict[tuple, list[Demand]] = field(default_factory=dict)  # (process, args) -> demands
    found: dict[tuple, tuple[frozenset, list, frozenset | None]] = field(default_factory=dict)  # `candidates`
    drafts: dict[tuple, tuple] = field(default_factory=dict)  # QuickScheduler.draft's, for all nodes
    placing: dict[str, bool] = field(default_factory=dict)  # see `place_key`
    actors: dict[tuple[str, str], str | None] = field(default_factory=dict)  # see `actor`

    def __post_init__(self) -> None:
        self.types = {i.uri: i.types for i in self.model.world.individuals()}
        self.robot_needs = robot_needs(self.model)

    def is_a(self, cls: str, value: m.Const) -> bool:
        """runtime.program.type_ok with the world's individuals indexed."""
        if cls.startswith(m.XSD):
            return not value.is_individual
        if not value.is_individual:
            return False
        return cls == THING or cls in self.types.get(str(value.value), ())

    def need(self, proc: m.AtomicProcess) -> m.Condition:
        """The positive conjuncts of the process's precondition (solved to bind arguments)."""
        if proc.uri not in self.needs:
            self.needs[proc.uri] = m.And(tuple(positive_conjuncts(proc.preconditions)))
        return self.needs[proc.uri]

    def pool(self, proc: m.AtomicProcess, param: m.Parameter, term: m.Term) -> list[m.Const] | None:
        """Values for an input no precondition fixed; None for an output the step leaves open."""
        key = (proc.uri, param.uri, term.id.split(INSTANCE, 1)[0] if isinstance(term, m.Var) else "")
        if key not in self.pools:
            self.pools[key] = self._pool(proc, param, term)
        return self.pools[key]

    def _pool(self, proc: m.AtomicProcess, param: m.Parameter, term: m.Term) -> list[m.Const] | None:
        world = self.model.world
        if param.role is not m.Role.INPUT:
            assumed = dict(proc.assumed).get(param.uri)
            return [assumed] if isinstance(assumed, m.Const) else None
        if param.is_data:
            return []  # an open data input cannot be enumerated
        if param.uri == proc.agent:
            pool = [m.Const(r.uri) for r in world.robots.values()
                    if all(r.has_capability(c) for c in proc.requires)]
        else:
            pool = [m.Const(uri) for uri in self.types]
        pool = [v for v in pool if self.is_a(param.type, v) and self.is_a(term.type, v)]  # type: ignore
        needs = self.robot_needs.get(term.id.split(INSTANCE, 1)[0], ()) if isinstance(term, m.Var) else ()
        return [v for v in pool if not needs or self.capable(str(v.value), needs)]

    def capable(self, uri: str, needs: frozenset[str] | tuple) -> bool:
        """Whether `uri` is a robot with hardware of every class in `needs`."""
        robot = self.model.world.robots.get(uri)
        return robot is not None and all(robot.has_capability(c) for c in needs)

    def fits(self, proc: m.AtomicProcess, w: Waiting, values: Env) -> bool:
        """Whether solved values fit the parameters' and the Perform's terms' types."""
        for uri, term in w.perform.args:
            param = proc.parameter(uri)
            value = values.get(param.var)
            if value is None:
                continue
            if not self.is_a(param.type, value):
                return False
            if isinstance(term, m.Var) and not self.is_a(term.type, value):
                return False
        return True

    def complete(self, proc: m.AtomicProcess, w: Waiting, values: Env) -> Iterator[dict[str, m.Const]]:
        """Every full argument assignment extending solved `values` (open inputs from their pools)."""
        def options(uri: str, term: m.Term) -> list[m.Const] | None:
            param = proc.parameter(uri)
            value = values.get(param.var)
            return [value] if value is not None else self.pool(proc, param, term)

        pools = [(uri, options(uri, term)) for uri, term in w.perform.args]
        if all(pool is None or len(pool) == 1 for _, pool in pools):  # the usual case: one assignment
            yield {uri: pool[0] for uri, pool in pools if pool is not None}
            return
        yield from assignments(pools)

    def actor(self, proc: m.AtomicProcess, args: dict[str, m.Const]) -> str | None:
        """The acting robot's URI; None for agent-less steps, "" when it is not a capable robot."""
        agent = args.get(proc.agent) if proc.agent else None
        if agent is None:
            return None
        key = (proc.uri, str(agent.value))
        if key not in self.actors:  # the capability test, once per process and robot
            self.actors[key] = acting_robot(proc, args, self.model.world)
        return self.actors[key]

    def placed(self, w: Waiting, env: Env, sched: QuickScheduler, times: list[int],
               classes: Classes | None = None) -> list[Placed]:
        """Each argument assignment at the first of `times` where its preconditions and resources fit.

        The same as the baseline's earliest() over every assignment, but only
        assignments whose positive preconditions hold at a time are tried then,
        and of assignments alike up to twins (`classes`, runtime.greedy_twins) one only.
        """
        proc = self.model.processes[w.perform.process]
        if not isinstance(proc, m.AtomicProcess):
            return []
        done: dict[tuple, Placed | None] = {}
        for t in times:
            for key, args in self._fresh(proc, w, env, sched.state(t), done, classes(t) if classes else None):
                done[key] = sched.at(t, proc, args, self.actor(proc, args), w.perform.uri)
        return [hit for hit in done.values() if hit is not None]

    def _fresh(self, proc: m.AtomicProcess, w: Waiting, env: Env, state: State, done: dict,
               cls: Classer | None) -> Iterator[tuple[tuple, dict[str, m.Const]]]:
        """Assignments whose positive preconditions hold in `state`, not placed yet; one per twin class.

        A class one of whose members was placed at an earlier time is skipped: its
        other members (the colas standing next to the one picked) would only be
        the same step later.
        """
        reps: dict[tuple, tuple[tuple, dict[str, m.Const]] | None] = {}
        for key, args in self.candidates(proc, w, env, state):
            twin = tuple((k, cls(v)) for k, v in args.items()) if cls else key
            if done.get(key) is not None:
                reps[twin] = None
            elif twin not in reps:
                reps[twin] = (key, args)
            else:
                rep = reps[twin]
                if rep is not None and _order(key) < _order(rep[0]):
                    reps[twin] = (key, args)  # the least by name: the same one in every run
        return (rep for rep in reps.values() if rep is not None)

    def shape(self, term: m.Term, env: Env) -> object:
        """What a Perform's term means to `placed`: its type and value, or type and hardware needs if open."""
        if isinstance(term, m.Var):
            value = env.get(term)
            if value is not None:
                return term.type, value
            return term.type, self.robot_needs.get(term.id.split(INSTANCE, 1)[0], frozenset())
        return term

    def alike(self, w: Waiting, env: Env) -> tuple:
        """What `placed` reads of a Perform: Performs with the same key get the same steps."""
        return w.perform.uri, w.perform.process, tuple((uri, self.shape(t, env)) for uri, t in w.perform.args)

    def candidates(self, proc: m.AtomicProcess, w: Waiting, env: Env,
                   state: State) -> list[tuple[tuple, dict[str, m.Const]]]:
        """Full assignments whose positive preconditions hold in `state` (remembered per state).

        They depend on the Perform only through the values `env` gives its terms and
        the types (and pools) of its open ones, so the PickUps of a dozen guests'
        instances share one answer.
        """
        where = place_key(proc, state, self.placing)
        key = (id(state.facts), id(where), self.alike(w, env))
        hit = self.found.get(key)
        if hit is not None and hit[0] is state.facts and hit[2] is where:
            return hit[1]
        out = []
        for values in solutions(self.need(proc), state, _param_env(proc, w, env)):
            if self.fits(proc, w, values):
                out += [(tuple((k, v.value) for k, v in args.items()), args)
                        for args in self.complete(proc, w, values)]
        if len(self.found) > MAX_FOUND:
            self.found.clear()
        self.found[key] = (state.facts, out, where)
        return out


def _order(key: tuple) -> tuple[str, ...]:
    return tuple(str(v) for _, v in key)

def options(program: Program, held: Held, timeline: Timeline, grounder: Grounder,
            twins: Twins | None = None, named: frozenset[str] = frozenset(),
            alike: int | None = None) -> list[Option]:
    """Every next step the program allows, at its earliest start, from every configuration.

    With `twins`, steps alike up to interchangeable individuals are offered once
    (runtime.greedy_twins; `named`: individuals that are never twins, the goal's).
    With `alike`, of Performs alike (`Grounder.alike`: the PickUps of a dozen
    ordered guests that nothing of has run yet) only the first `alike` in frontier
    order are offered: their steps are the same, and the rules give ties to the
    first anyway; a begun instance has bound values and is alike no more.
    """
    floor = max((s.start for s in program.steps), default=0)
    live = tuple(h for h in held if h[2] > floor)  # nothing ending by the floor can block a step
    sched = QuickScheduler(program.model, timeline, live, floor, known=grounder.demands,
                           drafts=grounder.drafts, placing=grounder.placing)
    classes = _classes(twins, sched, program, timeline, floor, named) if twins else None
    ends = sorted({e for _, _, e in live})
    out: dict[tuple, Option] = {}
    steps: dict[tuple, list[Placed]] = {}  # the steps of Performs alike (a dozen guests' PickUps)
    uses: dict[tuple, int] = {}
    for cfg in program.configs:
        for w, env, entered in frontier(replace(program, configs=(cfg,)), timeline):
            t0 = max(floor, w.ready.t)
            times = [t0] + [e for e in ends if e > t0]
            key = (tuple(times), grounder.alike(w, env))
            uses[key] = uses.get(key, 0) + 1
            if alike is not None and uses[key] > alike:
                continue
            if key not in steps:
                steps[key] = grounder.placed(w, env, sched, times, classes)
            path = program.static.run_of_waiting(w)  # the runs it serves: replays read it so
            for step, items in steps[key]:
                step = PlanStep(step.start, step.duration, step.process, step.args, step.robot, path)
                option = Option(step, items, cfg, w, env, entered)
                out.setdefault((id(w), step.start, step.args, id(cfg)), option)
    return list(out.values())


def _classes(twins: Twins, sched: QuickScheduler, program: Program, timeline: Timeline, floor: int,
             named: frozenset[str]) -> Classes:
    """Twin classes at each time, computed once per time of this search node."""
    pinned = pins(program.configs, (s for s in timeline.steps if s.end > floor), named)
    memo: dict[int, Classer] = {}

    def at(t: int) -> Classer:
        if t not in memo:
            memo[t] = twins.classer(sched.state(t).facts, pinned)
        return memo[t]

    return at
