"""The validator: known-good and known-bad plans per construct, resources, and progression."""

from __future__ import annotations

import pickle
from dataclasses import replace

import pytest
from builders import EX, OP, action, composite, perform, sequence_of_two, single_model
from val_builders import A1, A2, A3, of_construct, plan, step, then_a3

from compiler import model as m
from compiler.errors import ModelError
from runtime.plan import Plan
from runtime.program import (
    Bindings,
    ProgressError,
    as_dict,
    final,
    initial_program,
    is_final,
    next_performs,
    progress,
)
from runtime.validate import ValidationResult, Verdict, validate

OPEN = m.Atom(EX + "open", (m.Const(EX + "door"),))


def verdict(model_goal, *steps) -> ValidationResult:
    model, goal = model_goal
    return validate(plan(*steps), model, goal)


# -------------------------------------------------------------- orders ----
@pytest.mark.parametrize("start2, ok", [(100, True), (150, True), (50, False), (0, False)])
def test_sequence_order(start2, ok):
    result = verdict(sequence_of_two(), step(A1, 0), step(A2, start2, "PICO"))
    assert result.ok is ok


def test_sequence_reason_names_step_construct_and_time():
    result = verdict(sequence_of_two(), step(A1, 0), step(A2, 50, "PICO"))
    assert result.reason == ("Arbitrary_Action_2 by PICO at t=50 starts before "
                             "Arbitrary_Action_1 (Sequence seq) ends at t=100")
    assert result.step is not None and result.step.start == 50


def test_sequence_in_wrong_order_is_invalid():
    assert not verdict(sequence_of_two(), step(A2, 0), step(A1, 100)).ok


@pytest.mark.parametrize("kind, a3_start, a3_robot, ok", [
    (m.SplitJoin, 200, "AMIGO", True), (m.SplitJoin, 100, "AMIGO", False),
    (m.SplitJoin, 0, "PICO", False),
    (m.Split, 100, "AMIGO", True), (m.Split, 0, "PICO", True),  # a3 even before a2 starts
])
def test_split_join_waits_for_its_children_split_does_not(kind, a3_start, a3_robot, ok):
    """Sequence(kind(a1, a2), a3) with a1 at 0..100 and a2 at 100..200."""
    result = verdict(then_a3(kind), step(A1, 0, "AMIGO"), step(A2, 100, "PICO"),
                     step(A3, a3_start, a3_robot))
    assert result.ok is ok
    if not ok:
        assert ("(Sequence seq) ends at t=200" in result.reason if a3_start else
                "comes too early in Sequence seq: Perform p2 (Arbitrary_Action_2) has not been "
                "executed" in result.reason)


@pytest.mark.parametrize("kind", [m.Split, m.SplitJoin])
def test_parallel_children_must_all_run(kind):
    result = verdict(then_a3(kind), step(A1, 0), step(A3, 100))
    assert not result.ok and "Arbitrary_Action_2" in result.reason


# ------------------------------------------------------------- choices ----
@pytest.mark.parametrize("steps, ok", [
    ([(A1, 0)], True), ([(A2, 0)], True), ([(A1, 0), (A2, 0)], False), ([], False),
])
def test_choice_exactly_one(steps, ok):
    robots = ["AMIGO", "PICO"]
    result = verdict(of_construct(m.Choice), *(step(a, t, robots[i]) for i, (a, t) in
                                                enumerate(steps)))
    assert result.ok is ok


@pytest.mark.parametrize("starts, ok", [
    ((0, 100), True), ((100, 0), True), ((0, 50), False), ((0, 0), False), ((50, 0), False),
])
def test_any_order_never_overlaps(starts, ok):
    result = verdict(of_construct(m.AnyOrder), step(A1, starts[0], "AMIGO"),
                     step(A2, starts[1], "PICO"))
    assert result.ok is ok
    if not ok:
        assert "Any-Order anyorder" in result.reason


def if_model(door_open: bool):
    body = m.IfThenElse(EX + "if", OPEN, perform(A1, "p1"), perform(A2, "p2"))
    model, goal = single_model(lambda _: body, [A1, A2])
    if door_open:
        model.world.facts.add(m.Atom(OPEN.predicate, OPEN.args))
    return model, goal


@pytest.mark.parametrize("door_open, branch, ok", [
    (True, A1, True), (True, A2, False), (False, A2, True), (False, A1, False),
])
def test_if_then_else_takes_the_branch_the_state_says(door_open, branch, ok):
    result = verdict(if_model(door_open), step(branch, 0))
    assert result.ok is ok
    if not ok:
        assert "If-Then-Else if" in result.reason


def _opener(name: str = "OpenDoor", precondition: m.Condition = m.TRUE,
            effects: tuple[m.Effect, ...] = (m.Effect(OPEN),), ticks: int = 100) -> m.AtomicProcess:
    """A one-robot action with the given precondition and effects."""
    robot = m.Parameter(EX + f"{name}_robot", "robot", OP + "Robot", m.Role.INPUT)
    return m.AtomicProcess(uri=EX + name, name=name, parameters=(robot,), agent=robot.uri,
                           duration=m.Duration(ticks), preconditions=precondition,
                           results=(m.Result(effects=effects),))


@pytest.mark.parametrize("a3_start, ok", [(150, True), (100, False)])
def test_an_empty_branch_may_be_tested_until_its_successor_starts(a3_start, ok):
    """Split-Join(open_door, Sequence(a1, If(open, nothing, a2), a3)): no a2 once the door is open."""
    opener = _opener(ticks=150)
    body = m.SplitJoin(EX + "sj", (perform(opener, "p0"), m.Sequence(EX + "seq", (
        perform(A1, "p1"), m.IfThenElse(EX + "if", OPEN, None, perform(A2, "p2")),
        perform(A3, "p3")))))
    mg = single_model(lambda _: body, [opener, A1, A2, A3])
    result = verdict(mg, step(opener, 0, "PICO"), step(A1, 0), step(A3, a3_start))
    assert result.ok is ok


@pytest.mark.parametrize("steps, ok", [
    (("open",), True),  # the If ran first, instantly: the door was closed, its branch empty
    (("open", "a1"), True),  # the If ran after the door opened: A1
    (("a1", "open"), False),  # A1 while the door is still closed
    (("a1",), False),  # the door never opens
])
def test_an_instant_any_order_child_may_run_before_the_others(steps, ok):
    """Any-Order(open_door, If(open, a1, nothing)): the If reads the door when it runs."""
    opener = _opener(ticks=100)
    body = m.AnyOrder(EX + "any", (perform(opener, "p0"),
                                    m.IfThenElse(EX + "if", OPEN, perform(A1, "p1"), None)))
    mg = single_model(lambda _: body, [opener, A1])
    made = {"open": lambda t: step(opener, t, "AMIGO"), "a1": lambda t: step(A1, t, "AMIGO")}
    result = verdict(mg, *(made[name](100 * k) for k, name in enumerate(steps)))
    assert result.ok is ok, result.reason


def any_order_with_split(*kids: m.Construct):
    """Any-Order(kids) over a1..a3; `Split(x)` children hold the lock for no time."""
    return single_model(lambda _: m.AnyOrder(EX + "any", kids), [A1, A2, A3])


P1, P2, P3 = perform(A1, "p1"), perform(A2, "p2"), perform(A3, "p3")
SPLIT2 = m.Split(EX + "split", (P2,))


@pytest.mark.parametrize("a1, a2, ok", [
    ((0, "AMIGO"), (0, "PICO"), True),  # hypothesis found aries' plan for this one rejected
    ((0, "AMIGO"), (50, "PICO"), True), ((50, "AMIGO"), (0, "PICO"), True),
    ((100, "AMIGO"), (0, "AMIGO"), True), ((0, "AMIGO"), (50, "AMIGO"), False),  # one robot
])
def test_a_split_any_order_child_runs_its_branches_beside_the_others(a1, a2, ok):
    """Any-Order(a1, Split(a2)): the Split goes first, instantly; its a2 runs detached."""
    result = verdict(any_order_with_split(P1, SPLIT2), step(A1, *a1), step(A2, *a2))
    assert result.ok is ok, result.reason


def test_a_released_split_does_not_free_the_lock_for_the_other_children():
    result = verdict(any_order_with_split(P1, SPLIT2, P3), step(A1, 0, "AMIGO"),
                     step(A3, 50, "PICO"), step(A2, 150, "PICO"))
    assert result.reason == ("Arbitrary_Action_3 by PICO at t=50 starts before "
                             "Arbitrary_Action_1 (Any-Order any) ends at t=100")


def test_a_released_split_waits_for_what_precedes_the_any_order():
    """Sequence(a3, Any-Order(a1, Split(a2))): a2 only after a3."""
    body = m.Sequence(EX + "seq", (P3, m.AnyOrder(EX + "any", (P1, SPLIT2))))
    mg = single_model(lambda _: body, [A1, A2, A3])
    assert verdict(mg, step(A3, 0), step(A1, 100), step(A2, 100, "PICO")).ok
    result = verdict(mg, step(A3, 0), step(A1, 100), step(A2, 50, "PICO"))
    assert result.reason == ("Arbitrary_Action_2 by PICO at t=50 starts before "
                             "Arbitrary_Action_3 (Sequence seq) ends at t=100")


def test_a_released_split_must_still_run():
    result = verdict(any_order_with_split(P1, SPLIT2), step(A1, 0))
    assert not result.ok and "Perform p2 (Arbitrary_Action_2) has not been executed" in result.reason


@pytest.mark.parametrize("second_start, ok", [(50, False), (0, False), (100, True)])
def test_a_fact_a_step_deletes_is_used_up_when_it_starts(second_start, ok):
    """Two takers of one open door: the second may not use it while the first still runs."""
    taker = _opener("Take", OPEN, (m.Effect(OPEN, positive=False),))
    reopen = _opener("Reopen")
    body = m.Sequence(EX + "seq", (m.SplitJoin(EX + "sj", (perform(taker, "t1"),
                                                           perform(taker, "t2"))),))
    if second_start == 100:  # sequential: the door must be opened again in between
        body = m.Sequence(EX + "seq", (perform(taker, "t1"), perform(reopen, "r"),
                                       perform(taker, "t2")))
    mg = single_model(lambda _: body, [taker, reopen])
    mg[0].world.facts.add(OPEN)
    steps = [step(taker, 0, "AMIGO"), step(taker, second_start, "PICO")]
    if second_start == 100:
        steps = [step(taker, 0), step(reopen, 100), step(taker, 200)]
    assert verdict(mg, *steps).ok is ok


def test_a_branch_condition_is_read_with_what_its_first_step_binds():
    """If(not holding(?r, ?d)) then Grab(?r, ?d): AMIGO already holds x, and grabs y."""
    holding = EX + "holding"
    r, d = m.Var(EX + "r", OP + "Robot"), m.Var(EX + "d", EX + "Item")
    robot = m.Parameter(EX + "Grab_robot", "robot", OP + "Robot", m.Role.INPUT)
    item = m.Parameter(EX + "Grab_item", "item", EX + "Item", m.Role.INPUT)
    grab = m.AtomicProcess(uri=EX + "Grab", name="Grab", parameters=(robot, item), agent=robot.uri,
                           duration=m.Duration(100), results=(m.Result(effects=(
                               m.Effect(m.Atom(holding, (robot.var, item.var))),)),))
    body = m.IfThenElse(EX + "if", m.Not(m.Atom(holding, (r, d))),
                        m.Perform(EX + "g", grab.uri, ((robot.uri, r), (item.uri, d))))
    model, goal = single_model(lambda _: body, [grab])
    for name in ("x", "y"):
        model.world.things[EX + name] = m.Thing(EX + name, name, frozenset({EX + "Item"}))
    model.world.facts.add(m.Atom(holding, (m.Const(EX + "AMIGO"), m.Const(EX + "x"))))
    y = replace(step(grab, 0), args=step(grab, 0).args + ((item.uri, m.Const(EX + "y")),))
    x = replace(y, args=step(grab, 0).args + ((item.uri, m.Const(EX + "x")),))
    assert verdict((model, goal), y).ok
    assert not verdict((model, goal), x).ok


def test_if_condition_is_read_when_the_branch_starts():
    """Sequence(open_door, If(open, a1, a2)): a1, since the door is open once open_door ends."""
    opener = m.AtomicProcess(
        uri=EX + "OpenDoor", name="OpenDoor", parameters=A3.parameters[:0] + (
            m.Parameter(EX + "OpenDoor_robot", "robot", OP + "Robot", m.Role.INPUT),),
        agent=EX + "OpenDoor_robot", duration=m.Duration(10),
        results=(m.Result(effects=(m.Effect(OPEN),)),))
    body = m.Sequence(EX + "seq", (perform(opener, "p0"), m.IfThenElse(
        EX + "if", OPEN, perform(A1, "p1"), perform(A2, "p2"))))
    mg = single_model(lambda _: body, [opener, A1, A2])
    assert verdict(mg, step(opener, 0), step(A1, 10)).ok
    assert not verdict(mg, step(opener, 0), step(A2, 10)).ok


# --------------------------------------------------------------- loops ----
def finished(proc: m.AtomicProcess) -> m.Atom:
    return m.Atom(m.FINISHED, (m.Const(proc.uri),))


def while_model():
    """Seed A1.7: Repeat-While(not finished(a1), a1)."""
    body = m.RepeatWhile(EX + "while", m.Not(finished(A1)), perform(A1, "p1"))
    return single_model(lambda _: body, [A1])


def until_model():
    """Seed A1.8: Repeat-Until(finished(a1), a1)."""
    body = m.RepeatUntil(EX + "until", finished(A1), perform(A1, "p1"))
    return single_model(lambda _: body, [A1])


@pytest.mark.parametrize("build", [while_model, until_model])
@pytest.mark.parametrize("runs, ok", [(0, False), (1, True), (2, False)])
def test_loop_on_finished_runs_once(build, runs, ok):
    result = verdict(build(), *(step(A1, 100 * i) for i in range(runs)))
    assert result.ok is ok


def knock_model():
    """Repeat-While(not open, knock): the first knock fails, the second opens the door."""
    tried = m.Atom(EX + "knocked", (m.Const(EX + "door"),))
    knock = m.AtomicProcess(
        uri=EX + "Knock", name="Knock", agent=EX + "Knock_robot", duration=m.Duration(5),
        parameters=(m.Parameter(EX + "Knock_robot", "robot", OP + "Robot", m.Role.INPUT),),
        results=(m.Result(tried, (m.Effect(OPEN),)), m.Result(m.Not(tried), (m.Effect(tried),))))
    body = m.RepeatWhile(EX + "while", m.Not(OPEN), perform(knock, "knock"))
    return single_model(lambda _: body, [knock]), knock


@pytest.mark.parametrize("knocks, ok", [(1, False), (2, True), (3, False)])
def test_while_loop_fails_then_succeeds(knocks, ok):
    model_goal, knock = knock_model()
    result = verdict(model_goal, *(step(knock, 5 * i) for i in range(knocks)))
    assert result.ok is ok
    if knocks == 1:
        assert "Repeat-While while" in result.reason


def test_while_iterations_may_use_different_robots():
    model_goal, knock = knock_model()
    assert verdict(model_goal, step(knock, 0, "AMIGO"), step(knock, 5, "PICO")).ok


def test_loop_iterations_are_sequential():
    model_goal, knock = knock_model()
    result = verdict(model_goal, step(knock, 0, "AMIGO"), step(knock, 3, "PICO"))
    assert not result.ok and "Repeat-While while" in result.reason


# --------------------------------------------------------------- steps ----
PICK = action("PickUp", requires=("Arm",))
LOOK = action("Look", requires=("Camera",))
GO = action("GoTo", travel=True)


@pytest.mark.parametrize("robot, ok", [("AMIGO", True), ("PICO", False)])
def test_capability(robot, ok):
    result = verdict(single_model(lambda a: perform(a[0], "p"), [PICK]), step(PICK, 0, robot))
    assert result.ok is ok
    if not ok:
        assert result.reason == "PickUp by PICO at t=0: PICO has no Arm, required by PickUp"


@pytest.mark.parametrize("proc, robots, ok", [
    (LOOK, ("AMIGO", "AMIGO"), False),  # one Kinect
    (LOOK, ("AMIGO", "PICO"), True),
    (PICK, ("AMIGO", "AMIGO"), True),  # two arms
    (A1, ("AMIGO", "AMIGO"), False),  # no hardware named: the whole robot
    (A1, ("AMIGO", "PICO"), True),
])
def test_hardware_serves_one_step_at_a_time(proc, robots, ok):
    twice = single_model(lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1"),
                                                            perform(a[0], "p2"))), [proc])
    result = verdict(twice, step(proc, 0, robots[0]), step(proc, 50, robots[1]))
    assert result.ok is ok
    if not ok:
        assert "overlaps" in result.reason and result.step.start == 50


@pytest.mark.parametrize("second, robot, start, ok", [
    (A1, "AMIGO", 50, False),  # a whole-robot step during an Arm step of the same robot
    (A1, "AMIGO", 100, True),  # right after it
    (A1, "PICO", 50, True),
    (LOOK, "AMIGO", 50, True),  # another item of the same robot
])
def test_whole_robot_steps_overlap_nothing_of_their_robot(second, robot, start, ok):
    both = single_model(lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1"),
                                                           perform(a[1], "p2"))), [PICK, second])
    for first, later in ((step(PICK, 0), step(second, start, robot)),
                         (step(second, 0, robot), step(PICK, start))):
        result = verdict(both, first, later)
        assert result.ok is ok
        if not ok:
            assert "overlaps" in result.reason and result.step == later


@pytest.mark.parametrize("duration, ok", [(100, True), (99, False), (101, False)])
def test_duration(duration, ok):
    result = verdict(single_model(lambda a: perform(a[0], "p"), [A1]), step(A1, 0, duration=duration))
    assert result.ok is ok
    if not ok:
        assert f"lasts {duration} ticks, modelled 100" in result.reason


def travel_model():
    go = lambda a, tag, to: perform(a[0], tag, to=m.Const(EX + to))  # noqa: E731
    return single_model(lambda a: m.Sequence(EX + "seq", (go(a, "g1", "near"), go(a, "g2", "far"))),
                        [GO])


@pytest.mark.parametrize("d1, d2, ok", [
    (130, 150, True),  # 3 m, then 5 m from near to far, at 1 m/s and 0.1 s ticks
    (130, 140, False),  # 4 m would be from the start location: the robot moved
    (100, 150, False),
])
def test_travel_time_follows_the_robot(d1, d2, ok):
    result = verdict(travel_model(), step(GO, 0, duration=d1, to="near"),
                     step(GO, d1, duration=d2, to="far"))
    assert result.ok is ok


def _work_near():
    """Sequence(GoTo near, Work): Work needs its robot at `near` (op:at), as PlaceOnTray does."""
    base = action("Work")
    robot = base.parameters[0].var
    work = replace(base, preconditions=m.Atom(OP + "at", (robot, m.Const(EX + "near"))))
    model, goal = single_model(lambda a: m.Sequence(EX + "seq", (
        perform(a[0], "go", to=m.Const(EX + "near")), perform(a[1], "work"))), [GO, work])
    model.world.facts.add(m.Atom(OP + "at", (m.Const(EX + "AMIGO"), m.Const(EX + "start"))))
    return (model, goal), work


@pytest.mark.parametrize("robot, ok", [("AMIGO", True), ("PICO", False)])
def test_robot_positions_follow_travel(robot, ok):
    model_goal, work = _work_near()
    result = verdict(model_goal, step(GO, 0, duration=130, to="near"), step(work, 130, robot))
    assert result.ok is ok


def test_one_target_location_at_a_time():
    twice = single_model(lambda a: m.SplitJoin(EX + "sj", (
        perform(a[0], "g1", to=m.Const(EX + "near")), perform(a[0], "g2", to=m.Const(EX + "near")))),
        [GO])
    result = verdict(twice, step(GO, 0, "AMIGO", 130, "near"), step(GO, 10, "PICO", 130, "near"))
    assert not result.ok and "location near" in result.reason


def test_wrong_argument_type_and_agent():
    bad = step(A1, 0)
    bad = type(bad)(0, 100, A1.uri, ((A1.parameters[0].uri, m.Const(EX + "near")),), EX + "near")
    result = verdict(single_model(lambda a: perform(a[0], "p"), [A1]), bad)
    assert not result.ok and "not a Robot" in result.reason


def test_step_of_unknown_or_composite_process():
    model, goal = sequence_of_two()
    result = validate(Plan([type(step(A1, 0))(0, 1, goal.process, ())]), model, goal)
    assert not result.ok and "composite" in result.reason


# ----------------------------------------------------------- variables ----
def shared_robot_model():
    """Seed B1.2.2: Split-Join(a1(?r), a2(?r)) with one variable: one robot."""
    r = m.Var(EX + "r", OP + "Robot")
    body = m.SplitJoin(EX + "sj", (perform(A1, "p1", robot=r), perform(A2, "p2", robot=r)))
    return single_model(lambda _: body, [A1, A2])


@pytest.mark.parametrize("robots, ok", [(("AMIGO", "AMIGO"), True), (("AMIGO", "PICO"), False)])
def test_same_variable_is_one_robot(robots, ok):
    result = verdict(shared_robot_model(), step(A1, 0, robots[0]), step(A2, 100, robots[1]))
    assert result.ok is ok
    if not ok:
        assert "?r is" in result.reason and "AMIGO" in result.reason


def nested_model():
    """Split-Join(Perform inner(r1), Perform inner(r2)); inner(r) = Sequence(a1(r), a2(r))."""
    r = m.Parameter(EX + "inner_r", "r", OP + "Robot", m.Role.INPUT)
    inner = composite("inner", m.Sequence(EX + "iseq", (
        perform(A1, "i1", robot=r.var), perform(A2, "i2", robot=r.var))), (r,))
    calls = tuple(m.Perform(EX + f"call{i}", process=inner.uri,
                            args=((r.uri, m.Var(EX + f"x{i}", OP + "Robot")),)) for i in (1, 2))
    model, goal = single_model(lambda _: m.SplitJoin(EX + "sj", calls), [A1, A2])
    model.processes[inner.uri] = inner
    return model, goal


@pytest.mark.parametrize("second, ok", [("AMIGO", True), ("PICO", False)])
def test_composite_parameters_bind_per_perform(second, ok):
    result = verdict(nested_model(), step(A1, 0, "AMIGO"), step(A1, 0, "PICO"),
                     step(A2, 100, "PICO"), step(A2, 100 if second == "PICO" else 200, second))
    assert result.ok is ok


# ----------------------------------------------------- missing / extra ----
def test_unexecuted_step():
    result = verdict(sequence_of_two(), step(A1, 0))
    assert result.verdict is Verdict.INVALID
    assert result.reason == ("the goal program is unfinished: "
                             "Perform p2 (Arbitrary_Action_2) has not been executed")


def test_extra_step():
    result = verdict(sequence_of_two(), step(A1, 0), step(A2, 100), step(A1, 200))
    assert not result.ok and "matches no remaining Perform" in result.reason


def test_invalid_result_needs_a_reason():
    with pytest.raises(ValueError):
        ValidationResult(Verdict.INVALID)


@pytest.mark.parametrize("starts, deadline, expected", [
    ((0, 100), 0.0, Verdict.UNDECIDED),  # past before the first step: no verdict, whatever the plan
    ((0, 50), 0.0, Verdict.UNDECIDED),
    ((0, 100), 1e18, Verdict.VALID),  # a deadline far off: the verdict alone, the same verdict
    ((0, 50), 1e18, Verdict.INVALID),
])
def test_a_deadline_bounds_the_check(starts, deadline, expected):
    model, goal = sequence_of_two()
    result = validate(plan(step(A1, starts[0]), step(A2, starts[1], "PICO")), model, goal, deadline=deadline)
    assert result.verdict is expected
    valid = expected is Verdict.VALID
    assert result.ok is valid and (result.reason != "") is not valid


def test_no_verdict_needs_a_reason():
    with pytest.raises(ValueError):
        ValidationResult(Verdict.UNDECIDED)


def test_unknown_goal_is_a_model_error():
    model, _ = sequence_of_two()
    with pytest.raises(ModelError, match="not a process"):
        initial_program(model, m.Goal(EX + "nope"))


# ------------------------------------------------------------- progress ----
def test_progress_through_a_sequence():
    model, goal = sequence_of_two()
    start = initial_program(model, goal)
    assert next_performs(start) == {EX + "p1"} and not final(start)
    after = progress(start, [step(A1, 0)])
    assert next_performs(after) == {EX + "p2"} and not final(after)
    assert final(progress(after, [step(A2, 100)]))


def test_progress_rejects_an_illegal_step():
    model, goal = sequence_of_two()
    with pytest.raises(ProgressError, match="Sequence seq") as err:
        progress(initial_program(model, goal), [step(A1, 0), step(A2, 10)])
    assert err.value.step.start == 10


def test_progress_tracks_facts_and_locations():
    model, goal = travel_model()
    after = progress(initial_program(model, goal), [step(GO, 0, duration=130, to="near")])
    assert after.location(EX + "AMIGO") == EX + "near"
    assert m.Atom(m.FINISHED, (m.Const(GO.uri), m.Const(EX + "AMIGO"), m.Const(EX + "near"))) \
        in after.facts


def test_final_of_loops():
    model, goal = while_model()
    start = initial_program(model, goal)
    assert not final(start)  # a1 has not finished: the loop must run
    assert final(progress(start, [step(A1, 0)]))
    model, goal = until_model()
    assert not final(initial_program(model, goal))  # the body runs at least once


def test_final_of_split_waits_for_its_children():
    model, goal = then_a3(m.Split)
    after = progress(initial_program(model, goal), [step(A3, 0, "PICO")])
    done, why = is_final(after)
    assert not done and "has not been executed" in why
    assert next_performs(after) == {EX + "p1", EX + "p2"}


# ------------------------------------------------------------ symmetry ----
def test_many_identical_branches_validate_quickly():
    """Interchangeable anonymous branches are tried once, not in every order."""
    n = 40
    mg = single_model(lambda a: m.SplitJoin(EX + "sj", tuple(
        m.Sequence(EX + f"s{i}", (perform(a[0], f"p{i}"), perform(a[1], f"q{i}")))
        for i in range(n))), [A1, A2])
    robots = ("AMIGO", "PICO")
    steps = [s for i in range(n) for s in (step(A1, 200 * (i // 2), robots[i % 2]),
                                           step(A2, 200 * (i // 2) + 100, robots[i % 2]))]
    assert verdict(mg, *steps).ok
    result = verdict(mg, *steps[:-1])
    assert not result.ok and "has not been executed" in result.reason


def test_shared_variable_breaks_the_symmetry():
    """Split-Join(a1(?r), a1(?r), a1(?s)): the two ?r steps must share a robot."""
    r = m.Var(EX + "r", OP + "Robot")
    mg = single_model(lambda a: m.SplitJoin(EX + "sj", (
        perform(a[0], "p1", robot=r), perform(a[0], "p2", robot=r), perform(a[0], "p3"))), [A1])
    assert verdict(mg, step(A1, 0, "AMIGO"), step(A1, 0, "PICO"), step(A1, 100, "AMIGO")).ok
    assert verdict(mg, step(A1, 0, "PICO"), step(A1, 0, "AMIGO"), step(A1, 100, "AMIGO")).ok
    assert not verdict(mg, step(A1, 0, "AMIGO"), step(A1, 0, "PICO"), step(A1, 100, "PICO"),
                       step(A1, 200, "AMIGO")).ok


def test_agentless_web_service_skips_robot_checks():
    lookup = m.AtomicProcess(uri=EX + "Lookup", name="Lookup", parameters=(),
                             duration=m.Duration(7))
    mg = single_model(lambda a: perform(a[0], "p"), [lookup])
    assert verdict(mg, step(lookup, 0, robot=None)).ok
    assert not verdict(mg, step(lookup, 0, robot=None, duration=8)).ok


@pytest.mark.parametrize("body", [None, m.Sequence(EX + "empty", ())])
def test_endless_empty_loop_terminates_as_unfinished(body):
    mg = single_model(lambda a: m.RepeatWhile(EX + "w", m.TRUE, body), [A1])
    result = verdict(mg)
    assert not result.ok and "Repeat-While w" in result.reason


def test_bindings_keep_their_dict_view_through_extension_and_pickling():
    x, y = m.Var(EX + "x", OP + "Robot"), m.Var(EX + "y", OP + "Robot")
    first = Bindings([(x, m.Const(EX + "AMIGO"))])
    grown = first.extended({y: m.Const(EX + "PICO")})
    assert as_dict(first) == {x: m.Const(EX + "AMIGO")}  # made on demand, then shared
    assert grown == frozenset({(x, m.Const(EX + "AMIGO")), (y, m.Const(EX + "PICO"))})
    assert as_dict(grown) == dict(grown) and first.as_dict() == {x: m.Const(EX + "AMIGO")}
    back = pickle.loads(pickle.dumps(grown))
    assert isinstance(back, Bindings) and back == grown and as_dict(back) == dict(grown)
