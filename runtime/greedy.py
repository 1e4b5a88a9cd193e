"""A fast constructive planner: list scheduling over the interpreter's frontier.

`construct(model, goal, timeout)` builds a first plan in about a second on
the default party, where the baseline's enumeration (runtime.baseline) finds
none in a minute and aries needs about three. Like
the baseline it walks the interpreter (runtime.program, the validator's
semantics) and places every step at the earliest time the plan so far allows,
in nondecreasing start order; unlike it, it
- reads bindings off the preconditions (runtime.greedy_steps) instead of
  trying every value of every open input;
- commits to the reading of the Perform it chose, so the configurations do not
  multiply with every PickUp that could serve any guest;
- drops configurations that must take a step whose needs can never hold, and
  ranks last the steps that destroy what a waiting step needs now
  (runtime.greedy_deadends): the baseline's party search fails because a tray
  robot drives to a side table for a guest's drink early on, and the dead end
  shows only about fifteen steps later;
- ranks the candidates by a priority rule (runtime.greedy_rank) and backtracks
  only a little: a few alternatives per step within a node budget, then the
  next rule. Every rule that finishes gives a plan; the cheapest by the ranked
  objective (makespan, robots, busy time) that the validator accepts is returned.
Validating the party's plan costs about as much again (the validator keeps
every reading of every PickUp); a caller that validates itself passes check=False.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.baseline import objective, step_limit
from runtime.baseline_steps import Held, is_done
from runtime.feasibility import no_plan_reason
from runtime.greedy_deadends import DeadEnds
from runtime.greedy_rank import ORDER, RULES, Ranked, rank
from runtime.greedy_sift import Sifter
from runtime.greedy_static import Statics, statics
from runtime.greedy_steps import Grounder, Option, options
from runtime.greedy_timeline import GrowingTimeline, advance
from runtime.greedy_twins import Twins, goal_named
from runtime.plan import Plan
from runtime.program import Program, initial_program
from runtime.timeline import Timeline
from runtime.validate import validate

log = logging.getLogger(__name__)

PLANNER_NAME = "greedy"
WIDTH = 3  # live alternatives tried per step before backtracking further up
NODE_FACTOR = 4  # node budget of one rule: this many times the depth bound
ALIKE = 2  # Performs alike offered per node (runtime.greedy_steps.options; a dozen guests' PickUps)
MAX_CONFIGS = 8  # readings kept per node (twins and all-constant Performs stay ambiguous)


@dataclass
class _Frame:
    program: Program
    held: Held
    timeline: GrowingTimeline
    children: Iterator[Ranked] | None  # None: the program is finished
    tried: int = 0  # live children entered so far


@dataclass(frozen=True)
class Known:
    """What every pass over one model shares: grounding caches, dead-end tests, static facts."""

    grounder: Grounder
    deadends: DeadEnds
    statics: Statics
    twins: Twins
    sifter: Sifter


def know(model: m.ProcessModel) -> Known:
    """The shared facts of a model, computed once for all passes."""
    grounder = Grounder(model)
    deadends, facts = DeadEnds(model, grounder), statics(model)
    return Known(grounder, deadends, facts, Twins(model), Sifter(model, deadends, facts))


# (rule, strict) in the order tried: runtime.greedy_rank.ORDER, measured on parties, hospital, fleet and
# nested instances; its permissive pass last catches programs that must undo what a waiting step needs
PASSES: tuple[tuple[str, bool], ...] = ORDER


@dataclass
class Search:
    """One depth-first pass under one priority rule, with a node budget."""

    model: m.ProcessModel
    goal: m.Goal
    rule: tuple[str, ...]
    strict: bool  # skip steps that destroy what a waiting step needs (else: try them last)
    deadline: float
    known: Known
    nodes: int = 0
    limit: int = field(init=False)
    named: frozenset[str] = field(init=False)  # the goal's individuals: never twins
    stack: list[_Frame] | None = field(init=False, default=None)  # kept: a run cut by its deadline goes on
    stop: Callable[[], bool] | None = None  # turning true cuts the run as the deadline does

    def __post_init__(self) -> None:
        self.limit = step_limit(self.model, self.goal)
        self.named = goal_named(self.goal)

    @property
    def cut(self) -> bool:
        """Whether the last run stopped at its deadline or stop() with search left (run again to go on)."""
        return bool(self.stack) and self.nodes < NODE_FACTOR * self.limit

    def run(self) -> Program | None:
        """The first finished program this rule reaches, or None (budget, deadline or no plan)."""
        if self.stack is None:
            start = initial_program(self.model, self.goal)
            self.stack = [self.frame(start, (), GrowingTimeline(self.model, ()))]
        stack = self.stack
        budget = NODE_FACTOR * self.limit
        while stack and self.nodes < budget and time.monotonic() < self.deadline and \
                not (self.stop is not None and self.stop()):
            top = stack[-1]
            if top.children is None:
                return top.program
            ranked = next(top.children, None) if top.tried < WIDTH else None
            if ranked is None or (ranked.clobbers and self.strict):
                stack.pop()
                continue
            option = ranked.option
            timeline = top.timeline.extend(option.step)
            child = self.commit(top.program, option, timeline)
            if child is not None and len(child.steps) <= self.limit:
                top.tried += 1
                held = top.held + tuple((r, option.step.start, option.step.end) for r in option.items)
                stack.append(self.frame(child, held, timeline))
        return None

    def frame(self, program: Program, held: Held, timeline: GrowingTimeline) -> _Frame:
        """A search frame: finished programs carry no children, others their ranked options."""
        self.nodes += 1
        if is_done(program, timeline):
            return _Frame(program, held, timeline, None)
        found = self.sift(options(program, held, timeline, self.known.grounder, self.known.twins, self.named,
                                  ALIKE), timeline)
        ranked = rank(found, timeline, self.rule, self.known.statics, self.known.deadends.musts)
        return _Frame(program, held, timeline, iter(ranked))

    def sift(self, found: list[Option], timeline: GrowingTimeline) -> list[Option]:
        """The options worth ranking: live ones, a few per Perform and robot (runtime.greedy_sift)."""
        return self.known.sifter.sift(found, timeline)

    def commit(self, program: Program, option: Option, timeline: GrowingTimeline) -> Program | None:
        """The program after the option's step, read as the option's Perform; None if dead.

        `timeline` holds the program's steps and the option's step.
        """
        nxt = advance(replace(program, configs=(option.config,)), option.step, timeline)
        if nxt is None:
            return None
        mine = tuple(c for c in nxt.configs if _binds(c[1], option))
        states = _future_states(timeline, option.step.start)
        live = tuple(c for c in mine or nxt.configs if not self.known.deadends.dead(c[0], dict(c[1]), states))
        return replace(nxt, configs=live[:MAX_CONFIGS]) if live else None


def _binds(env: frozenset, option: Option) -> bool:
    """Whether a configuration reads the step as the option's Perform (its variables took the values)."""
    values, bound = dict(option.step.args), dict(env)
    terms = [(u, t) for u, t in option.waiting.perform.args if isinstance(t, m.Var) and u in values]
    return bool(terms) and all(bound.get(t) == values[u] for u, t in terms)


def _future_states(timeline: Timeline, floor: int) -> list:
    """The states later steps may start in: now, and after each running step ends."""
    times = sorted({s.end for s in timeline.steps if s.end > floor})
    return [timeline.state_at(t) for t in [floor, *times]]


def _plan(program: Program, model: m.ProcessModel) -> Plan:
    return Plan(list(program.steps), tick=model.world.tick, planner=PLANNER_NAME)


def construct(model: m.ProcessModel, goal: m.Goal, timeout: float = 60.0, budget: float = 1.0,
              passes: tuple[tuple[str, bool], ...] = PASSES, check: bool = True,
              stop: Callable[[], bool] | None = None) -> Plan | None:
    """A plan built by list scheduling, the cheapest of the passes run, or None.

    `passes` are (rule name, strict) pairs (runtime.greedy_rank.RULES), run in
    turn until one finds a plan; further passes run only while less than
    `budget` seconds have gone by. The plan is validated (runtime.validate)
    unless `check` is False, for a caller that validates every plan itself.
    `stop()` turning true ends the pass under way and skips the rest (a caller
    running passes beside a planner stops when the planner is done).
    None means no pass finished within `timeout` seconds, or the cheap "no
    plan" checks (runtime.feasibility) fired: it proves nothing about solvability.
    """
    t0 = time.monotonic()
    if no_plan_reason(model, goal):
        return None
    job = Construction(model, goal, passes, budget)
    job.run(t0 + timeout, stop)
    return job.best(check)


class Construction:
    """`construct`'s passes as a job that stops at a deadline and, run again, goes on where it
    stopped: a first plan begun in the foreground is finished beside an engine, not begun again."""

    def __init__(self, model: m.ProcessModel, goal: m.Goal, passes: tuple[tuple[str, bool], ...] = PASSES,
                 budget: float = 1.0) -> None:
        self.model, self.goal, self.passes, self.budget = model, goal, passes, budget
        self.known = know(model)
        self.found: list[Plan] = []
        self.next = 0  # the pass to run, or the one a deadline cut
        self.search: Search | None = None  # the pass a deadline cut
        self.spent = 0.0  # seconds run so far, all runs (the budget counts these)

    def run(self, deadline: float, stop: Callable[[], bool] | None = None) -> None:
        """Run passes until the deadline, `stop()`, the budget after a plan, or the last pass."""
        t0 = time.monotonic()
        while self.next < len(self.passes) and time.monotonic() < deadline:
            over = self.spent + time.monotonic() - t0 >= self.budget
            if self.found and over or stop is not None and stop():
                break
            name, strict = self.passes[self.next]
            if self.search is None:
                self.search = Search(self.model, self.goal, RULES[name], strict, deadline, self.known)
            self.search.deadline, self.search.stop = deadline, stop
            done = self.search.run()
            if done is None and self.search.cut:
                break  # the next run goes on with this pass
            if done is not None:
                self.found.append(_plan(done, self.model))
            log.debug("greedy %s%s: %s, %d nodes, %.2f s", name, " (strict)" if strict else "",
                      f"makespan {self.found[-1].makespan} ticks" if done is not None else "no plan",
                      self.search.nodes, self.spent + time.monotonic() - t0)
            self.search, self.next = None, self.next + 1
        self.spent += time.monotonic() - t0

    def best(self, check: bool = True) -> Plan | None:
        """The cheapest plan found so far (validated when `check`), or None."""
        best = _cheapest(self.found, self.model, self.goal, check)
        log.info("greedy: %s in %.2f s (%d of %d passes)",
                 f"makespan {best.makespan} ticks" if best else "no plan",
                 self.spent, len(self.found), len(self.passes))
        return best


def _cheapest(found: list[Plan], model: m.ProcessModel, goal: m.Goal, check: bool) -> Plan | None:
    """The cheapest plan by the ranked objective (that the validator accepts, when `check`)."""
    return next((p for p in sorted(found, key=objective) if not check or _valid(p, model, goal)), None)


def _valid(plan: Plan, model: m.ProcessModel, goal: m.Goal) -> bool:
    verdict = validate(plan, model, goal)
    if not verdict.ok:
        log.warning("greedy: a plan failed validation (%s)", verdict.reason)
    return verdict.ok
