"""The validator on big party plans: readings later steps cannot finish are dropped, verdicts unchanged."""

from __future__ import annotations

import functools
import json
from dataclasses import replace
from pathlib import Path

import pytest

from compiler import model as m
from compiler.gen_party import write_party_family
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime import program as pg
from runtime.journal import step_from
from runtime.lookahead import Lookahead
from runtime.plan import Plan
from runtime.timeline import Timeline
from runtime.validate import ValidationResult, Verdict, check_step, resource_problem, validate

DATA = Path(__file__).parent / "data" / "validate"
CP = "http://owlsplan.org/domains/cocktail_party#"


@functools.cache
def party(robots: int, guests: int, dest: Path) -> tuple[m.ProcessModel, m.Goal]:
    """A generated party (seed 1) written under `dest`: the instance the stored plans are for."""
    model = load(write_party_family(dest / f"r{robots}g{guests}", 1, robots, guests))
    return model, resolve_goal(model, None)


@pytest.fixture(scope="module")
def dest(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("parties")


def stored(name: str) -> Plan:
    doc = json.loads((DATA / name).read_text(encoding="utf-8"))
    return Plan([step_from(s) for s in doc["steps"]], doc["tick"], doc["encoding"], doc["planner"])


def replay_all(plan: Plan, model: m.ProcessModel, goal: m.Goal) -> ValidationResult | pg.Program:
    """The validator without pruning (as before runtime.lookahead): its result, or the program if valid."""
    timeline = Timeline(model, plan.steps)
    for step in plan.steps:
        problem = check_step(step, model, timeline)
        if problem:
            return ValidationResult(Verdict.INVALID, problem, step)
    try:
        program = pg.progress(pg.initial_program(model, goal), plan.steps)
    except pg.ProgressError as err:
        return ValidationResult(Verdict.INVALID, err.reason, err.step)
    conflict = resource_problem(plan.steps, model)
    if conflict:
        return ValidationResult(Verdict.INVALID, *conflict)
    done, why = pg.is_final(program)
    return program if done else ValidationResult(Verdict.INVALID, why)


SMALL = ["party-s1-robots2-guests4__aries.json", "party-s1-robots2-guests4__greedy.json"]


def test_big_party_plan_validates_with_few_readings(dest: Path) -> None:
    """The 4x12 greedy plan (88 steps, 12 guests served alike) validates; readings stay few."""
    model, goal = party(4, 12, dest)
    plan = stored("party-s1-robots4-guests12__greedy.json")
    assert validate(plan, model, goal).ok
    look, widest = Lookahead(model, sorted(plan.steps, key=pg.step_order)), [0]

    def keep(configs, i):
        kept = look(configs, i)
        widest[0] = max(widest[0], len(kept))
        return kept

    program = pg.progress(pg.initial_program(model, goal), plan.steps, keep=keep)
    assert pg.is_final(program)[0]
    assert look.pruned > 100 and widest[0] <= 20  # unpruned: 1848 readings at step 36


@pytest.mark.parametrize("name", SMALL + ["party-s1-robots4-guests12__greedy.json"])
def test_judging_parts_early_keeps_the_readings_judging_after_each_step_keeps(name: str, dest: Path) -> None:
    """Lookahead.viable (parts judged as a step is consumed) drops exactly the readings __call__ would."""
    model, goal = party(*((4, 12) if "guests12" in name else (2, 4)), dest)
    steps = sorted(stored(name).steps, key=pg.step_order)
    late, early = Lookahead(model, steps), Lookahead(model, steps)
    after = pg.progress(pg.initial_program(model, goal), steps, keep=lambda c, i: late(c, i))
    during = pg.progress(pg.initial_program(model, goal), steps, keep=early)
    assert set(during.configs) == set(after.configs) and pg.is_final(during)[0]
    assert early.pruned > 0 and late.pruned > 0


@pytest.mark.parametrize("name", SMALL)
def test_pruning_keeps_every_finished_reading(name: str, dest: Path) -> None:
    """Every reading that ends finished without pruning survives pruning (so verdicts agree)."""
    model, goal = party(2, 4, dest)
    plan = stored(name)
    every = pg.progress(pg.initial_program(model, goal), plan.steps)
    look = Lookahead(model, sorted(plan.steps, key=pg.step_order))
    pruned = pg.progress(pg.initial_program(model, goal), plan.steps, keep=look)
    ctx = pg.Ctx(every.static, every.timeline(), consumed=len(plan.steps))
    finished = {c for c in every.configs if pg._final(c[0], c[1], ctx)}
    assert finished and finished <= set(pruned.configs) <= set(every.configs)


def _corruptions(plan: Plan) -> dict[str, Plan]:
    """Broken copies: a step dropped (first, middle, last), a Deliver/HandOver for the wrong guest."""
    steps = plan.steps
    drops = (0, len(steps) // 2, len(steps) - 1)
    out = {f"drop{i}": Plan(steps[:i] + steps[i + 1:], plan.tick) for i in drops}
    serve = next(i for i, s in enumerate(steps) if s.process in (CP + "Deliver", CP + "HandOver"))
    guest = next(u for u, _ in steps[serve].args if u.endswith("_guest"))
    other = next(v for s in steps for u, v in s.args
                 if u.endswith("_guest") and v != steps[serve].arg(guest))
    wrong = replace(steps[serve], args=tuple((u, other if u == guest else v) for u, v in steps[serve].args))
    out["wrong-guest"] = Plan(steps[:serve] + [wrong] + steps[serve + 1:], plan.tick)
    late = replace(steps[-1], start=steps[-1].start + 5000)
    out["last-late"] = Plan(steps[:-1] + [late], plan.tick)  # valid: nothing waits for it
    return out


@pytest.mark.parametrize("name", SMALL)
def test_corrupted_plans_get_the_same_verdict_and_violation(name: str, dest: Path) -> None:
    """Pruning changes neither the verdict nor the first violation reported."""
    model, goal = party(2, 4, dest)
    for what, plan in _corruptions(stored(name)).items():
        before, now = replay_all(plan, model, goal), validate(plan, model, goal)
        if isinstance(before, pg.Program):
            assert now.ok, what
        else:
            assert (now.verdict, now.reason, now.step) == (before.verdict, before.reason, before.step), what


def test_corrupted_big_plan_is_rejected_as_before(dest: Path) -> None:
    """A 4x12 plan without its second DetectDrink is rejected with the unpruned replay's violation."""
    model, goal = party(4, 12, dest)
    plan = stored("party-s1-robots4-guests12__greedy.json")
    second = [i for i, s in enumerate(plan.steps) if s.process == CP + "DetectDrink"][1]
    broken = Plan(plan.steps[:second] + plan.steps[second + 1:], plan.tick)
    before, now = replay_all(broken, model, goal), validate(broken, model, goal)
    assert isinstance(before, ValidationResult) and not now.ok  # later, a PickUp reads a drink as full
    assert (now.reason, now.step) == (before.reason, before.step)


@pytest.mark.parametrize("hint", ["swapped", "junk", "innermost-only"])
def test_wrong_path_hints_do_not_make_a_valid_plan_invalid(hint: str, dest: Path) -> None:
    """Paths are hints: a valid plan whose paths name other guests' Performs (or nothing) stays valid."""
    model, goal = party(2, 4, dest)
    plan = stored("party-s1-robots2-guests4__aries.json")
    steps = plan.steps
    if hint == "swapped":  # each step gets the path of another step of the same process
        by_process: dict[str, list[int]] = {}
        for i, s in enumerate(steps):
            by_process.setdefault(s.process, []).append(i)
        paths = {i: steps[ids[(k + 1) % len(ids)]].path for ids in by_process.values()
                 for k, i in enumerate(ids)}
        assert any(paths[i] != s.path for i, s in enumerate(steps))
    elif hint == "junk":
        paths = {i: (CP + "NoSuchConstruct",) for i in range(len(steps))}
    else:
        paths = {i: s.path[-1:] for i, s in enumerate(steps)}
    hinted = Plan([replace(s, path=paths[i]) for i, s in enumerate(steps)], plan.tick)
    assert validate(plan, model, goal).ok and validate(hinted, model, goal).ok


def test_lookahead_keeps_everything_when_no_reading_can_finish(dest: Path) -> None:
    """With no later steps every reading is doomed: all are kept, so the plain replay reports the failure."""
    model, goal = party(2, 4, dest)
    plan = stored("party-s1-robots2-guests4__greedy.json")
    look = Lookahead(model, sorted(plan.steps, key=pg.step_order))
    program = pg.progress(pg.initial_program(model, goal), plan.steps[:3])
    assert all(look.doomed(c, len(plan.steps) - 1) for c in program.configs)
    assert look(program.configs, len(plan.steps) - 1) == program.configs and look.pruned == 0


@pytest.mark.parametrize("cap", [1, 3])
@pytest.mark.parametrize("name", SMALL)
def test_a_capped_first_replay_changes_no_verdict_and_no_violation(cap: int, name: str, dest: Path,
                                                                    monkeypatch) -> None:
    """However few readings the witness replay keeps, validate agrees with the unpruned replay.

    A cap of one reading cuts nearly every step's readings, so both the capped
    pass's proofs (valid plans) and its fall-backs (broken ones) are exercised.
    """
    monkeypatch.setattr("runtime.validate.WITNESS_READINGS", cap)
    model, goal = party(2, 4, dest)
    plans = {"as stored": stored(name), **_corruptions(stored(name))}
    for what, plan in plans.items():
        before, now = replay_all(plan, model, goal), validate(plan, model, goal)
        if isinstance(before, pg.Program):
            assert now.ok, what
        else:
            assert (now.verdict, now.reason, now.step) == (before.verdict, before.reason, before.step), what


def test_a_capped_first_replay_rejects_the_broken_big_plan_as_before(dest: Path, monkeypatch) -> None:
    """On the 4x12 plan (whose unpruned replay outgrows memory) a cap of one changes neither verdict."""
    model, goal = party(4, 12, dest)
    plan = stored("party-s1-robots4-guests12__greedy.json")
    second = [i for i, s in enumerate(plan.steps) if s.process == CP + "DetectDrink"][1]
    broken = Plan(plan.steps[:second] + plan.steps[second + 1:], plan.tick)
    monkeypatch.setattr("runtime.validate.WITNESS_READINGS", 10**9)  # never cuts: the pruned replay alone
    uncapped = [validate(p, model, goal) for p in (plan, broken)]
    monkeypatch.setattr("runtime.validate.WITNESS_READINGS", 1)
    capped = [validate(p, model, goal) for p in (plan, broken)]

    def seen(results):
        return [(r.verdict, r.reason, r.step) for r in results]

    assert [r.ok for r in uncapped] == [True, False] and seen(capped) == seen(uncapped)


def test_the_capped_replay_alone_proves_the_big_plan_valid(dest: Path) -> None:
    """The 4x12 plan's first, capped replay cuts readings and still ends finished: no second pass."""
    model, goal = party(4, 12, dest)
    plan = stored("party-s1-robots4-guests12__greedy.json")
    look = Lookahead(model, sorted(plan.steps, key=pg.step_order), cap=3)
    program = pg.progress(pg.initial_program(model, goal), plan.steps, keep=look)
    assert look.cut > 0 and len(program.configs) <= 3 and pg.is_final(program)[0]
