"""The remaining program after executed steps (runtime.residual), compiled and planned again.

Catalogue folders give the seed's constructs; builders give the cases the
catalogue lacks (a two-step Choice branch, Any-Order under way, an observed
output). Every residual that is planned is also validated by plan_compiled.
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest
from builders import EX, OP, action, default_world, perform, single_model

from compiler import model as m
from compiler.encodings import create_encoding
from compiler.load import load
from compiler.pipeline import Compilation, resolve_goal
from runtime import program as pg
from runtime.execution import StepResult, StepStatus
from runtime.plan import Plan, PlanStep
from runtime.planning import plan_compiled
from runtime.residual import Residual, as_result, residual
from runtime.validate import validate

DOMAINS = Path(__file__).resolve().parents[1] / "domains"
CATALOGUE = DOMAINS / "catalogue"
TIMEOUT = 10.0
PAIRS = [("htn", "aries"), ("flat", "tamer"), ("classical", "fast-downward")]
FAILED, REFUSED = StepStatus.FAILED, StepStatus.REFUSED


def outcome(s: PlanStep, status: StepStatus = FAILED, end: int | None = None,
            outputs: tuple[tuple[str, m.Const], ...] = ()) -> StepResult:
    """How a step went (a failure or refusal carries a message)."""
    message = "" if status is StepStatus.SUCCEEDED else "simulated " + status.value
    return StepResult(s, status, s.start, s.end if end is None else end, outputs, message)


@functools.cache
def folder(test_id: str, goal: str | None = None) -> tuple[m.ProcessModel, m.Goal]:
    path = CATALOGUE / test_id if (CATALOGUE / test_id).is_dir() else DOMAINS / test_id
    model = load([path])
    return model, resolve_goal(model, goal)


def named(model: m.ProcessModel, name: str) -> m.AtomicProcess:
    return next(p for p in model.atomic if p.name == name)  # type: ignore[return-value]


def ind(model: m.ProcessModel, name: str) -> str:
    return next(i.uri for i in model.world.individuals() if i.name == name)


def step(model: m.ProcessModel, name: str, start: int, robot: str = "AMIGO",
         **args: str) -> PlanStep:
    """A step of the atomic process `name` by `robot`; `args` bind other inputs by local name."""
    proc = named(model, name)
    values = {proc.agent: m.Const(ind(model, robot))}
    for p in proc.inputs:
        for key, value in args.items():
            if p.name.endswith(key):
                values[p.uri] = m.Const(ind(model, value))
    ticks = proc.duration.ticks
    if proc.duration.travel_to:
        origin = model.world.robots[ind(model, robot)].location
        ticks += model.world.travel_ticks(ind(model, robot), origin,
                                          str(values[proc.duration.travel_to].value))
    return PlanStep(start, ticks, proc.uri, tuple(values.items()), ind(model, robot))


def replan(res: Residual, encoding: str = "htn", planner: str = "aries") -> Plan:
    """Compile the residual with `encoding` and plan it (plan_compiled validates the plan)."""
    compiled = create_encoding(encoding).compile(res.model, res.goal)
    return plan_compiled(Compilation(res.model, res.goal, compiled), planner, TIMEOUT,
                         polish=False).plan


def names(plan: Plan) -> list[str]:
    return [s.process.rsplit("#", 1)[-1] for s in plan.steps]


def performed(c: m.Construct | None) -> list[str]:
    """Local names of the processes a remaining program performs, in document order."""
    return [] if c is None else [x.process.rsplit("#", 1)[-1] for x in m.walk(c)
                                 if isinstance(x, m.Perform)]


# ------------------------------------------------------------ catalogue ---
@pytest.mark.parametrize("encoding,planner", PAIRS)
def test_sequence_after_first_step_plans_the_second(encoding: str, planner: str) -> None:
    model, goal = folder("A1.1")
    res = residual(model, goal, [step(model, "Arbitrary_Action_1", 0)], now=100)
    assert not res.done
    assert names(replan(res, encoding, planner)) == ["Arbitrary_Action_2"]


def test_sequence_after_both_steps_is_done() -> None:
    model, goal = folder("A1.1")
    steps = [step(model, "Arbitrary_Action_1", 0), step(model, "Arbitrary_Action_2", 100, "PICO")]
    res = residual(model, goal, steps, now=200)
    assert res.done and res.remaining is None
    assert replan(res).steps == []


@pytest.mark.parametrize("encoding,planner", PAIRS[:2])
def test_failed_step_in_while_loop_is_retried(encoding: str, planner: str) -> None:
    model, goal = folder("E2")
    a1 = step(model, "Arbitrary_Action_1", 0)
    a2 = step(model, "Arbitrary_Action_2", 100)
    res = residual(model, goal, [a1, (a2, False, ())], now=200)
    assert not any(f.predicate == m.FINISHED and named(model, "Arbitrary_Action_2").uri
                   in str(f.args[0].value) for f in res.model.world.facts)
    assert names(replan(res, encoding, planner)) == ["Arbitrary_Action_2", "Arbitrary_Action_3"]
    again = replace_start(a2, 200)
    res = residual(model, goal, [a1, outcome(a2), again], now=300)
    assert names(replan(res, encoding, planner)) == ["Arbitrary_Action_3"]
    robot = dict(res.goal.inputs)[model.process(goal.process).inputs[0].uri]
    assert robot == m.Const(ind(model, "AMIGO"))  # the loop's robot is the goal's: now chosen


def replace_start(s: PlanStep, start: int) -> PlanStep:
    return PlanStep(start, s.duration, s.process, s.args, s.robot)


@pytest.mark.parametrize("test_id,name", [("A1.7", "Arbitrary_Action_1"),
                                          ("A1.8", "Arbitrary_Action_1")])
def test_loop_until_finished(test_id: str, name: str) -> None:
    model, goal = folder(test_id)
    first = step(model, name, 0)
    failed = residual(model, goal, [outcome(first)], now=100)
    assert not failed.done and names(replan(failed)) == [name]
    assert residual(model, goal, [outcome(first), replace_start(first, 100)], 200).done


def test_split_join_after_one_child_keeps_the_other() -> None:
    model, goal = folder("A1.3")
    res = residual(model, goal, [step(model, "Arbitrary_Action_1", 0)], now=100)
    assert performed(res.remaining) == ["Arbitrary_Action_2"]
    assert names(replan(res, "flat", "tamer")) == ["Arbitrary_Action_2"]


@pytest.mark.parametrize("robot", ["AMIGO", "PICO"])
def test_a_variable_bound_in_one_branch_binds_the_others(robot: str) -> None:
    """B1.2.2: one robot variable across Split branches; after a1 by `robot` every step is its."""
    model, goal = folder("B1.2.2")
    res = residual(model, goal, [step(model, "Arbitrary_Action_1", 0, robot)], now=100)
    plan = replan(res)
    assert sorted(names(plan)) == [f"Arbitrary_Action_{i}" for i in (2, 3, 4)]
    assert {s.robot for s in plan.steps} == {ind(model, robot)}


def test_choice_of_single_actions_is_done_after_one() -> None:
    model, goal = folder("A1.4")
    assert residual(model, goal, [step(model, "Arbitrary_Action_2", 0, "PICO")], 100).done


def test_travel_starts_from_where_the_robot_drove() -> None:
    model, goal = folder("C3")
    drove = step(model, "TakeOrder", 0, "AMIGO", location="order_1")
    res = residual(model, goal, [drove], now=drove.end)
    amigo = ind(model, "AMIGO")
    assert res.model.world.robots[amigo].location == ind(model, "order_1")
    assert model.world.robots[amigo].location == ind(model, "start")  # the input is untouched
    plan = replan(res)
    (s,) = plan.steps  # AMIGO may take the second order at order_1 too: no driving then
    target = str(s.arg(named(model, "TakeOrder").duration.travel_to).value)
    origin = res.model.world.robots[s.robot].location  # type: ignore[index]
    assert s.duration == 100 + res.model.world.travel_ticks(s.robot, origin, target)  # type: ignore
    from_start = step(model, "TakeOrder", 0, "AMIGO", location="order_2")  # 40 ticks of driving
    assert not validate(Plan([from_start]), res.model, res.goal).ok
    from_order_1 = PlanStep(0, 150, from_start.process, from_start.args, amigo)  # 5 m away
    assert validate(Plan([from_order_1]), res.model, res.goal).ok


def test_capability_still_decides_the_robot_after_a_failure() -> None:
    model, goal = folder("D1.1")
    pick = step(model, "Arbitrary_Action_1", 0)
    res = residual(model, goal, [outcome(pick)], now=100)
    assert [s.robot for s in replan(res).steps] == [ind(model, "AMIGO")]


@pytest.mark.parametrize("status,left", [(StepStatus.SUCCEEDED, ["empty_2"]),
                                         (FAILED, ["empty_1", "empty_2"])])
def test_seed_experiment_failed_detection_keeps_looking(status: StepStatus, left: list) -> None:
    """FindEmptyDrinks: a failed DetectDrink (nothing seen) keeps its loop; a success ends it."""
    model, goal = folder("cocktail_party", "FindEmptyDrinks")
    detect = step(model, "DetectDrink", 0, "AMIGO", drink="empty_1", location="side_table_1")
    res = residual(model, goal, [outcome(detect, status)], now=detect.end)
    drink = next(p.uri for p in named(model, "DetectDrink").inputs if p.name.endswith("drink"))
    assert sorted(str(s.arg(drink).value).rsplit("#", 1)[-1] for s in replan(res).steps) == left


def test_feedback_loop_hands_out_each_action_in_turn() -> None:
    """Seed E1: plan, execute the first planned step, replan, until nothing is left."""
    model, goal = folder("E1")
    done: list[PlanStep] = []
    now = 0
    for _ in range(5):
        res = residual(model, goal, done, now)
        if res.done:
            break
        first = replan(res).steps[0]
        done.append(PlanStep(now + first.start, first.duration, first.process, first.args,
                             first.robot))
        now = done[-1].end
    assert res.done and names(Plan(done)) == ["Arbitrary_Action_1", "Arbitrary_Action_2"]


# ------------------------------------------------------------- builders ---
A1, A2, A3 = (action(f"Arbitrary_Action_{i}") for i in (1, 2, 3))


def bstep(proc: m.AtomicProcess, start: int, robot: str = "AMIGO",
          extra: tuple[tuple[str, m.Const], ...] = ()) -> PlanStep:
    args = ((proc.agent, m.Const(EX + robot)),) + extra
    return PlanStep(start, proc.duration.ticks, proc.uri, args, EX + robot)  # type: ignore[arg-type]


def test_loop_body_under_way_keeps_its_rest_then_the_loop() -> None:
    """while not finished(a2) do (a1; a2), after a1: a2, then the loop again (its test now false)."""
    model, goal = single_model(lambda a: m.RepeatWhile(
        EX + "loop", m.Not(m.Atom(m.FINISHED, (m.Const(a[1].uri),))),
        m.Sequence(EX + "body", (perform(a[0], "p1"), perform(a[1], "p2")))), [A1, A2])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert performed(res.remaining) == ["Arbitrary_Action_2", "Arbitrary_Action_1",
                                        "Arbitrary_Action_2"]
    uris = [c.uri for c in m.walk(res.remaining)]  # type: ignore[arg-type]
    known = {c.uri for p in model.composite if p.body for c in m.walk(p.body)}
    assert len(uris) == len(set(uris)) and not set(uris) & known  # encodings key tasks by URI
    assert all(pg.INSTANCE not in v for c in m.walk(res.remaining)  # type: ignore[arg-type]
               for v in pg.own_vars(c))
    assert names(replan(res)) == ["Arbitrary_Action_2"]


def test_split_in_a_sequence_runs_beside_the_rest() -> None:
    model, goal = single_model(lambda a: m.Sequence(EX + "seq", (
        m.Split(EX + "split", (perform(a[0], "p1"), perform(a[1], "p2"))), perform(a[2], "p3"))),
        [A1, A2, A3])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert sorted(performed(res.remaining)) == ["Arbitrary_Action_2", "Arbitrary_Action_3"]
    plan = replan(res)
    assert sorted(names(plan)) == ["Arbitrary_Action_2", "Arbitrary_Action_3"]
    assert plan.makespan == 100  # a3 need not wait for the Split's a2


def test_choice_after_its_branch_started_keeps_that_branch() -> None:
    model, goal = single_model(lambda a: m.Choice(EX + "choice", (
        m.Sequence(EX + "left", (perform(a[0], "p1"), perform(a[1], "p2"))),
        m.Sequence(EX + "right", (perform(a[2], "p3"), perform(a[1], "p4"))))), [A1, A2, A3])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert performed(res.remaining) == ["Arbitrary_Action_2"]
    assert not any(isinstance(c, m.Choice) for c in m.walk(res.remaining))  # type: ignore
    assert names(replan(res)) == ["Arbitrary_Action_2"]


def test_if_then_else_decided_keeps_its_branch() -> None:
    """The test (not finished(a3)) held when a1 started; later states cannot undo the decision."""
    never = m.Not(m.Atom(m.FINISHED, (m.Const(A3.uri),)))
    model, goal = single_model(lambda a: m.IfThenElse(
        EX + "if", never, m.Sequence(EX + "then", (perform(a[0], "p1"), perform(a[1], "p2"))),
        perform(a[2], "p3")), [A1, A2, A3])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert performed(res.remaining) == ["Arbitrary_Action_2"]
    assert not any(isinstance(c, m.IfThenElse) for c in m.walk(res.remaining))  # type: ignore
    assert names(replan(res, "flat", "tamer")) == ["Arbitrary_Action_2"]


def test_ambiguous_execution_prefers_a_final_configuration() -> None:
    model, goal = single_model(lambda a: m.Choice(EX + "choice", (
        perform(a[0], "p1"), m.Sequence(EX + "seq", (perform(a[0], "p2"), perform(a[1], "p3"))))),
        [A1, A2])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert len(res.program.configs) == 2 and res.done  # type: ignore[union-attr]


def test_any_order_child_under_way_finishes_first() -> None:
    model, goal = single_model(lambda a: m.AnyOrder(EX + "any", (
        m.Sequence(EX + "seq", (perform(a[0], "p1"), perform(a[1], "p2"))),
        perform(a[2], "p3"))), [A1, A2, A3])
    res = residual(model, goal, [bstep(A1, 0)], now=100)
    assert isinstance(res.remaining, m.Sequence)
    assert performed(res.remaining) == ["Arbitrary_Action_2", "Arbitrary_Action_3"]
    assert names(replan(res, "flat", "tamer")) == ["Arbitrary_Action_2", "Arbitrary_Action_3"]


DRINK = EX + "Drink"


def order_model() -> tuple[m.ProcessModel, m.Goal, m.AtomicProcess, m.AtomicProcess]:
    """TakeOrder outputs the ordered drink (assumed: cola); Serve takes it."""
    robot = m.Parameter(EX + "TakeOrder_robot", "robot", OP + "Robot", m.Role.INPUT)
    out = m.Parameter(EX + "TakeOrder_drink", "drink", DRINK, m.Role.OUTPUT)
    take = m.AtomicProcess(EX + "TakeOrder", "TakeOrder", (robot, out), agent=robot.uri,
                           duration=m.Duration(100), assumed=((out.uri, m.Const(EX + "cola")),))
    srobot = m.Parameter(EX + "Serve_robot", "robot", OP + "Robot", m.Role.INPUT)
    drink = m.Parameter(EX + "Serve_drink", "drink", DRINK, m.Role.INPUT)
    serve = m.AtomicProcess(EX + "Serve", "Serve", (srobot, drink), agent=srobot.uri,
                            duration=m.Duration(100))
    ordered = m.Var(EX + "ordered", DRINK)
    model, goal = single_model(lambda a: m.Sequence(EX + "seq", (
        perform(a[0], "p1", drink=ordered), perform(a[1], "p2", drink=ordered))), [take, serve])
    model.world = default_world()
    for name in ("cola", "water"):
        model.world.things[EX + name] = m.Thing(EX + name, name, frozenset({DRINK}))
    return model, goal, take, serve


@pytest.mark.parametrize("form", ["result", "tuple"])
def test_observed_output_replaces_the_assumed_value(form: str) -> None:
    model, goal, take, serve = order_model()
    planned = bstep(take, 0, extra=((take.outputs[0].uri, m.Const(EX + "cola")),))
    observed = ((take.outputs[0].uri, m.Const(EX + "water")),)
    done = outcome(planned, StepStatus.SUCCEEDED, outputs=observed) if form == "result" else \
        (planned, True, dict(observed))
    res = residual(model, goal, [done], now=100)
    (rest,) = [c for c in m.walk(res.remaining) if isinstance(c, m.Perform)]  # type: ignore
    assert rest.arg(serve.inputs[1].uri) == m.Const(EX + "water")
    (s,) = replan(res).steps
    assert s.arg(serve.inputs[1].uri) == m.Const(EX + "water")


def test_without_observation_the_assumed_value_stays() -> None:
    model, goal, take, serve = order_model()
    planned = bstep(take, 0, extra=((take.outputs[0].uri, m.Const(EX + "cola")),))
    res = residual(model, goal, [planned], now=100)
    (s,) = replan(res, "flat", "tamer").steps
    assert s.arg(serve.inputs[1].uri) == m.Const(EX + "cola")


def test_no_steps_plans_the_whole_goal() -> None:
    model, goal = folder("A1.1")
    res = residual(model, goal, [], now=0)
    assert names(replan(res)) == ["Arbitrary_Action_1", "Arbitrary_Action_2"]


def test_tuples_and_bare_steps_read_as_results() -> None:
    model, goal, take, _ = order_model()
    s = bstep(take, 0)
    assert as_result((s, False)).status is FAILED and as_result((s, REFUSED)).status is REFUSED
    assert as_result(s).ok and as_result((s, True, {"x": m.Const(1, m.XSD + "int")})).outputs


@pytest.mark.parametrize("status,plan", [(FAILED, ["Arbitrary_Action_2", "Arbitrary_Action_3"]),
                                         (REFUSED, ["Arbitrary_Action_3"])])
def test_a_failure_retracts_finished_a_refusal_does_not(status: StepStatus, plan: list) -> None:
    """E2 after a1, a2 and a later try of a2: a failure undoes finished(a2), the loop runs again."""
    model, goal = folder("E2")
    a1, a2 = step(model, "Arbitrary_Action_1", 0), step(model, "Arbitrary_Action_2", 100)
    res = residual(model, goal, [a1, a2, outcome(replace_start(a2, 200), status)], now=300)
    assert names(replan(res)) == plan


def test_a_failure_after_success_reopens_the_loop() -> None:
    model, goal = folder("A1.7")
    a1 = step(model, "Arbitrary_Action_1", 0)
    assert residual(model, goal, [a1], now=100).done
    res = residual(model, goal, [a1, outcome(replace_start(a1, 100))], now=200)
    assert not res.done and names(replan(res)) == ["Arbitrary_Action_1"]


def test_real_times_count_not_the_planned_ones() -> None:
    model, goal = folder("A1.1")
    a1 = step(model, "Arbitrary_Action_1", 0)
    res = residual(model, goal, [outcome(a1, StepStatus.SUCCEEDED, end=170)], now=170)
    assert res.program.now == 170 and not res.done  # type: ignore[union-attr]


def pick_model() -> tuple[m.ProcessModel, m.Goal, m.AtomicProcess]:
    """Pick(robot, can, place): needs at(can, place), then the robot holds the can."""
    params = tuple(m.Parameter(EX + f"Pick_{n}", n, t, m.Role.INPUT) for n, t in (
        ("robot", OP + "Robot"), ("can", EX + "Can"), ("place", OP + "Location")))
    robot, can, place = (p.var for p in params)
    at = m.Atom(OP + "at", (can, place))
    pick = m.AtomicProcess(EX + "Pick", "Pick", params, preconditions=at, results=(
        m.Result(effects=(m.Effect(at, False), m.Effect(m.Atom(EX + "holding", (robot, can))))),),
        agent=params[0].uri, duration=m.Duration(50))
    model, goal = single_model(lambda a: m.Sequence(EX + "seq", (
        perform(a[0], "p1"), perform(a[0], "p2"))), [pick])
    model.world.things[EX + "can"] = m.Thing(EX + "can", "can", frozenset({EX + "Can"}), EX + "near")
    model.world.facts.add(m.Atom(OP + "at", (m.Const(EX + "can"), m.Const(EX + "near"))))
    return model, goal, pick


def test_effects_move_things_and_facts() -> None:
    model, goal, pick = pick_model()
    args = tuple((p.uri, m.Const(EX + v)) for p, v in zip(pick.inputs, ("AMIGO", "can", "near"),
                                                               strict=True))
    first = PlanStep(0, 50, pick.uri, args, EX + "AMIGO")
    res = residual(model, goal, [first], now=50)
    world = res.model.world
    assert world.things[EX + "can"].location is None  # encodings read the field: no stale at(can)
    assert m.Atom(EX + "holding", (m.Const(EX + "AMIGO"), m.Const(EX + "can"))) in world.facts
    assert m.Atom(OP + "at", (m.Const(EX + "AMIGO"), m.Const(EX + "start"))) in world.facts
    verdict = validate(Plan([first]), res.model, res.goal)  # the can is no longer at `near`
    assert not verdict.ok and "precondition" in verdict.reason


def test_party_reading_that_strands_a_handed_over_can_is_not_chosen() -> None:
    """PickUp(cola_1), HandOver(cola_1, guest_2): not guest_1's pick + guest_2's "already held" path.

    That reading leaves HandOver(cola_1) to guest_1, which no step can enable
    any more (cola_1 is with guest_2); it ranks as small as the right one.
    """
    model, goal = folder("cocktail_party")
    history = [("FindGuest", dict(guest="guest_1", location="order_1")), ("AskOrder", dict(guest="guest_1")),
               ("FindGuest", dict(guest="guest_2", location="order_2")), ("AskOrder", dict(guest="guest_2")),
               ("PickUp", dict(drink="cola_1", location="bar")),
               ("HandOver", dict(drink="cola_1", kind="cola", guest="guest_2", location="serve_2"))]
    steps, t = [], 0
    for name, kw in history:
        steps.append(step(model, name, t, **kw))
        t = steps[-1].end
    res = residual(model, goal, steps, now=t)
    assert len(res.program.configs) > 1  # the ambiguity is real
    assert "HandOver" not in performed(res.remaining)  # guest_1's ServeDrink is still to be chosen
    assert sorted(performed(res.remaining)) == ["CleanupDrink", "CleanupDrink", "FindEmptyDrinks",
                                                "ServeDrink", "ServeGuest", "ServeGuest"]
