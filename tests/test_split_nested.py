"""Split nested inside other constructs: its successors do not wait for its branches (DESIGN semantics).

A Split is complete once entered, wherever it is, so a construct ending in
one is complete for its successors when its own steps end; the released
branches must still run before the goal is done. Every action lasts 100
ticks; AMIGO and PICO may each run one action at a time.
"""

from __future__ import annotations

import itertools

import pytest
from builders import EX, action, composite, perform, single_model
from val_builders import A1, A2, A3, plan, step

from compiler import model as m
from compiler.encodings import create_encoding
from compiler.pipeline import Compilation
from runtime.planning import plan_compiled
from runtime.program import initial_program, next_performs, progress
from runtime.validate import ValidationResult, validate

A4 = action("Arbitrary_Action_4")
PA, PB, PC, PD = perform(A1, "pa"), perform(A2, "pb"), perform(A3, "pc"), perform(A4, "pd")
ACTS = [A1, A2, A3, A4]
NAMES = {"a": A1, "b": A2, "c": A3, "d": A4}


def a_then_split_b() -> m.Construct:
    """Sequence(a, Split(b)): a part whose own line ends with a, b released after it."""
    return m.Sequence(EX + "inner", (PA, split_b()))


def sequence_then_c(first: m.Construct) -> m.Construct:
    return m.Sequence(EX + "outer", (first, PC))


def model_of(body: m.Construct, extra: tuple[m.CompositeProcess, ...] = ()):
    model, goal = single_model(lambda _: body, ACTS)
    for proc in extra:
        model.processes[proc.uri] = proc
    return model, goal


def via_composite():
    """Sequence(Perform part, c) with part = Sequence(a, Split(b)): not inlined in the htn encoding."""
    part = composite("part", a_then_split_b())
    return model_of(sequence_then_c(m.Perform(EX + "ppart", process=part.uri)), (part,))


def split_b() -> m.Split:
    return m.Split(EX + "split", (PB,))


def nested(wrap) -> m.Construct:
    """Sequence(Sequence(a, wrap(Split(b))), c)."""
    return sequence_then_c(m.Sequence(EX + "inner", (PA, wrap(split_b()))))


# Each shape orders c after a, and a Split(b) after a inside the first part.
SHAPES = {
    "Sequence(Sequence(a, Split(b)), c)": lambda: model_of(nested(lambda s: s)),
    "Sequence(Sequence(a, Sequence(Split(b))), c)": lambda: model_of(nested(
        lambda s: m.Sequence(EX + "deeper", (s,)))),
    "Sequence(Sequence(a, If(true, Split(b))), c)": lambda: model_of(nested(
        lambda s: m.IfThenElse(EX + "if", m.TRUE, s))),
    "Sequence(Choice(Sequence(a, Split(b))), c)": lambda: model_of(sequence_then_c(
        m.Choice(EX + "choice", (a_then_split_b(),)))),
    "Sequence(Perform part, c)": via_composite,
}


def verdict(model_goal, *steps) -> ValidationResult:
    model, goal = model_goal
    return validate(plan(*steps), model, goal)


def steps_of(spec: str):
    """'a@0 b@100/PICO' -> steps (robot AMIGO unless named)."""
    out = []
    for word in spec.split():
        name, when = word.split("@")
        start, _, robot = when.partition("/")
        out.append(step(NAMES[name], int(start), robot or "AMIGO"))
    return out


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("spec", [
    "a@0 b@100/PICO c@100",  # c beside b
    "a@0 c@100 b@150/PICO",  # b starts after c
    "a@0 c@100 b@200",  # one robot, c first
    "a@0 b@100 c@200",  # one robot, b first
])
def test_what_follows_a_nested_split_does_not_wait_for_its_branch(shape, spec):
    result = verdict(SHAPES[shape](), *steps_of(spec))
    assert result.ok, result.reason


@pytest.mark.parametrize("shape", SHAPES)
def test_what_follows_still_waits_for_the_part_before_the_split(shape):
    result = verdict(SHAPES[shape](), *steps_of("a@0 c@50/PICO b@150/PICO"))
    assert result.reason == ("Arbitrary_Action_3 by PICO at t=50 starts before "
                             "Arbitrary_Action_1 (Sequence outer) ends at t=100")


@pytest.mark.parametrize("shape", SHAPES)
def test_the_released_branch_still_waits_for_what_precedes_the_split(shape):
    result = verdict(SHAPES[shape](), *steps_of("a@0 b@50/PICO c@100"))
    assert not result.ok
    assert result.reason.startswith("Arbitrary_Action_2 by PICO at t=50 starts before "
                                    "Arbitrary_Action_1 ("), result.reason


@pytest.mark.parametrize("shape", SHAPES)
def test_the_released_branch_must_run_before_the_goal_is_done(shape):
    result = verdict(SHAPES[shape](), *steps_of("a@0 c@100"))
    assert not result.ok
    assert "Perform pb (Arbitrary_Action_2) has not been executed" in result.reason, result.reason


@pytest.mark.parametrize("shape", SHAPES)
def test_after_a_both_the_branch_and_the_successor_may_come_next(shape):
    model, goal = SHAPES[shape]()
    after = progress(initial_program(model, goal), steps_of("a@0"))
    assert next_performs(after) == {EX + "pb", EX + "pc"}


def test_c_before_a_is_too_early():
    result = verdict(SHAPES["Sequence(Sequence(a, Split(b)), c)"](), *steps_of("c@0 a@100 b@200"))
    assert result.reason == ("Arbitrary_Action_3 by AMIGO at t=0 comes too early in Sequence outer: "
                             "Perform pa (Arbitrary_Action_1) has not been executed")


# ----------------------------------------------------------- Split-Join ----
def split_join_then_c():
    """Sequence(Split-Join(Sequence(a, Split(b)), d), c): c joins on a and d, not on b."""
    return model_of(sequence_then_c(m.SplitJoin(EX + "sj", (a_then_split_b(), PD))))


@pytest.mark.parametrize("spec, reason", [
    ("a@0 d@0/PICO b@100/PICO c@100", ""),  # c after a and d, beside b
    ("a@0 d@0/PICO c@100 b@150/PICO", ""),
    ("a@0 d@50/PICO c@150 b@150/PICO", ""),
    ("a@0 d@50/PICO c@150 b@250/PICO", ""),
    ("a@0 d@50/PICO c@100 b@150/PICO",
     "Arbitrary_Action_3 by AMIGO at t=100 starts before Arbitrary_Action_4 (Sequence outer) ends at t=150"),
    ("a@0 d@0/PICO c@100", "Perform pb (Arbitrary_Action_2) has not been executed"),
])
def test_a_split_join_joins_on_its_branches_but_not_on_splits_inside_them(spec, reason):
    result = verdict(split_join_then_c(), *steps_of(spec))
    assert result.ok is (not reason), result.reason
    assert reason in result.reason


def test_a_split_directly_in_a_split_join_is_joined_at_once():
    """Sequence(Split-Join(Split(b), d), c): c after d, beside b."""
    mg = model_of(sequence_then_c(m.SplitJoin(EX + "sj", (split_b(), PD))))
    assert verdict(mg, *steps_of("d@0 c@100 b@100/PICO")).ok
    late = verdict(mg, *steps_of("d@0 b@0/PICO c@50/PICO"))
    assert late.reason.startswith("Arbitrary_Action_3 by PICO at t=50 starts before Arbitrary_Action_4")


# ------------------------------------------------------------ Any-Order ----
def any_order(*kids: m.Construct, then: m.Construct | None = None):
    """Any-Order(kids), followed by `then` in a Sequence when given."""
    body: m.Construct = m.AnyOrder(EX + "any", kids)
    return model_of(m.Sequence(EX + "outer", (body, then)) if then is not None else body)


@pytest.mark.parametrize("spec, reason", [
    ("a@0 c@100 b@100/PICO", ""),  # the lock passes on when a ends; b runs beside c
    ("a@0 c@100 b@200/PICO", ""),
    ("c@0 a@100 b@200/PICO", ""),  # the other order
    ("a@0 c@50/PICO b@150/PICO",
     "Arbitrary_Action_3 by PICO at t=50 starts before Arbitrary_Action_1 (Any-Order any) ends at t=100"),
    ("c@0 a@100 b@150/PICO", "Arbitrary_Action_2 by PICO at t=150 starts before Arbitrary_Action_1"),
    ("a@0 c@100", "Perform pb (Arbitrary_Action_2) has not been executed"),
])
def test_the_next_any_order_child_starts_before_a_released_branch_ends(spec, reason):
    result = verdict(any_order(a_then_split_b(), PC), *steps_of(spec))
    assert result.ok is (not reason), result.reason
    assert reason in result.reason


@pytest.mark.parametrize("spec, ok", [
    ("c@0 b@50/PICO", True),  # the Split-only child ran instantly before c: b beside c
    ("b@0/PICO c@0", True),
    ("c@0 b@100/PICO", True),
    ("c@0", False),
])
def test_an_any_order_child_of_only_a_split_holds_the_lock_for_no_time(spec, ok):
    """Any-Order(Sequence(Split(b)), c)."""
    child = m.Sequence(EX + "inner", (split_b(),))
    result = verdict(any_order(child, PC), *steps_of(spec))
    assert result.ok is ok, result.reason


@pytest.mark.parametrize("spec, ok", [
    ("a@0 c@100/PICO d@200 b@200/PICO", True),  # d after a and c, beside b
    ("a@0 c@100/PICO b@200/PICO d@200", True),
    ("a@0 c@100/PICO d@150 b@200/PICO", False),  # d before c ends
])
def test_what_follows_an_any_order_does_not_wait_for_its_released_branches(spec, ok):
    result = verdict(any_order(a_then_split_b(), PC, then=PD), *steps_of(spec))
    assert result.ok is ok, result.reason


# --------------------------------------------------------------- planner ----
@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_aries_plans_c_beside_b_and_the_validator_accepts_it(encoding):
    """aries proves the makespan optimal: c runs beside b, which the validator once rejected."""
    model, goal = SHAPES["Sequence(Sequence(a, Split(b)), c)"]()
    comp = Compilation(model, goal, create_encoding(encoding).compile(model, goal))
    result = plan_compiled(comp, "aries", 30.0, improve=10.0, polish=False)  # named: validated inside
    steps = {s.process: s for s in result.plan.steps}
    b, c = steps[A2.uri], steps[A3.uri]
    assert b.start < c.end and c.start < b.end, result.plan.steps  # they overlap
    assert validate(result.plan, model, goal).ok


# ------------------------------------------------------ exhaustive grid ----
def starts(s: dict, name: str) -> int:
    return s[name][0]


def after(s: dict, later_: str, *earlier: str) -> bool:
    """Step `later_` starts once every step in `earlier` has ended (each lasts 100 ticks)."""
    return all(starts(s, later_) >= starts(s, e) + 100 for e in earlier)


def apart(s: dict, x: str, y: str) -> bool:
    """Steps `x` and `y` do not overlap (an Any-Order's children)."""
    return after(s, x, y) or after(s, y, x)


def one_at_a_time(s: dict) -> bool:
    """No robot runs two steps at once."""
    return all(s[x][1] != s[y][1] or apart(s, x, y) for x, y in itertools.combinations(s, 2))


def any_order_then_d():
    return model_of(m.Sequence(EX + "outer", (m.AnyOrder(EX + "any", (a_then_split_b(), PC)), PD)))


# shape -> (model, its steps, the order the flat encoding imposes on them)
GRID = {
    "Sequence(Sequence(a, Split(b)), c)": (SHAPES["Sequence(Sequence(a, Split(b)), c)"], "abc",
                                           lambda s: after(s, "b", "a") and after(s, "c", "a")),
    "Sequence(Perform part, c)": (via_composite, "abc", lambda s: after(s, "b", "a") and after(s, "c", "a")),
    "Sequence(Split(Sequence(a, Split(b))), c)": (
        lambda: model_of(sequence_then_c(m.Split(EX + "out", (a_then_split_b(),)))), "abc",
        lambda s: after(s, "b", "a")),
    "Any-Order(Sequence(a, Split(b)), c)": (lambda: any_order(a_then_split_b(), PC), "abc",
                                            lambda s: after(s, "b", "a") and apart(s, "a", "c")),
    "Any-Order(a, Split(b), c)": (lambda: any_order(PA, split_b(), PC), "abc", lambda s: apart(s, "a", "c")),
    "Sequence(Any-Order(a, Split(b)), c)": (
        lambda: model_of(sequence_then_c(m.AnyOrder(EX + "any", (PA, split_b())))), "abc",
        lambda s: after(s, "c", "a")),
    "Sequence(Split-Join(Sequence(a, Split(b)), d), c)": (
        split_join_then_c, "abcd", lambda s: after(s, "b", "a") and after(s, "c", "a", "d")),
    "Sequence(Any-Order(Sequence(a, Split(b)), c), d)": (
        any_order_then_d, "abcd",
        lambda s: after(s, "b", "a") and apart(s, "a", "c") and after(s, "d", "a", "c")),
}


@pytest.mark.parametrize("shape", GRID)
def test_every_plan_on_a_small_grid_gets_the_flat_encodings_verdict(shape):
    """All start times (0, 50, 100, 200; 4 steps: 0, 100, 200) and robots: valid just when the order holds."""
    make, names, order = GRID[shape]
    model, goal = make()
    times = (0, 50, 100, 200) if len(names) == 3 else (0, 100, 200)
    wrong = []
    for when in itertools.product(times, repeat=len(names)):
        for robots in itertools.product(("AMIGO", "PICO"), repeat=len(names) - 1):
            s = dict(zip(names, zip(when, ("AMIGO", *robots), strict=True), strict=True))
            result = validate(plan(*(step(NAMES[x], t, r) for x, (t, r) in s.items())), model, goal)
            if result.ok != (order(s) and one_at_a_time(s)):
                wrong.append((s, result.reason))
    assert not wrong, wrong[:3]
