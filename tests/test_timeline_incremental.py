"""Incremental timelines (Timeline.extended, Program.timeline) answer exactly as timelines built afresh;
an atom matches the facts as argument-by-argument unification does; the shortcuts the interpreter takes
testing guards (changes_touching, verdicts shared up to renaming) answer as testing every change does."""

from __future__ import annotations

import functools
from dataclasses import replace

import pytest
from party_model import CP, party

from compiler import model as m
from compiler.world import AT
from runtime.greedy import construct
from runtime.greedy_deadends import _holds
from runtime.greedy_timeline import FactIndexes, GrowingTimeline, IndexedState, fact_index
from runtime.greedy_twins import Twins
from runtime.plan import PlanStep
from runtime.program import initial_program, progress, step_order
from runtime.timeline import State, Timeline, by_predicate, same_value, solutions


@functools.cache
def party_steps() -> tuple[PlanStep, ...]:
    """The greedy planner's plan for the default party, in consumption order."""
    model, goal = party()
    plan = construct(model, goal, timeout=60.0, budget=0.0)
    assert plan is not None, "the greedy planner found no party plan"
    return tuple(sorted(plan.steps, key=step_order))


def answers(timeline: Timeline) -> list:
    """Every public answer of a timeline at each moment that matters (and just after, and the end)."""
    model, _ = party()
    times = timeline.changes(-1, float("inf"))
    out: list = [times]
    for t in [0, *times, *(x + 1 for x in times), float("inf")]:
        state = timeline.state_at(t)
        out.append((t, state.facts, state.positions,
                    tuple(timeline.location_at(r, t) for r in model.world.robots)))
    return out


@pytest.mark.parametrize("cut", [0, 1, 5, 14, 27, 28])
def test_extended_answers_like_a_rebuild(cut: int) -> None:
    model, _ = party()
    steps = party_steps()
    fresh = Timeline(model, steps)
    grown = Timeline(model, steps[:cut]).extended(steps[cut:])
    assert answers(grown) == answers(fresh)


def test_extending_leaves_the_original_alone() -> None:
    model, _ = party()
    steps = party_steps()
    base = Timeline(model, steps[:10])
    before = answers(base)
    base.extended(steps[10:])
    assert answers(base) == before == answers(Timeline(model, steps[:10]))


def test_progress_keeps_the_timeline_of_its_steps() -> None:
    model, goal = party()
    program = initial_program(model, goal)
    for step in party_steps():
        program = progress(program, [step])
    assert answers(program.timeline()) == answers(Timeline(model, program.steps))
    copy = replace(program, configs=program.configs[:1])  # as pruning and capping make them
    assert copy.timeline() is program.timeline()
    assert replace(program, steps=program.steps[:3]).timeline() is not program.timeline()


@functools.cache
def grown_states() -> tuple[State, ...]:
    """The states of a timeline grown step by step, at every moment of every extension."""
    model, _ = party()
    timeline, out = GrowingTimeline(model, ()), []
    for step in sorted(party_steps(), key=lambda s: s.start):
        timeline = timeline.extend(step)
        out += [timeline.state_at(t) for t in timeline.changes(-1, float("inf"))]
    return tuple(out)


def test_a_grown_timeline_gives_equal_fact_and_position_sets_one_object() -> None:
    """What the caches keyed on a state's identity (candidates, twins, dead-end tests) count on."""
    seen: dict[frozenset, frozenset] = {}
    states = grown_states()
    for state in states:
        for atoms in (state.facts, state.positions):
            assert seen.setdefault(atoms, atoms) is atoms
    assert len(seen) < len(states)  # extensions replay states equal to their base's


def _counted(monkeypatch, owner, name: str) -> list[int]:
    """Count the calls of `owner.name` (a one-item list, read after the calls)."""
    calls, original = [0], getattr(owner, name)

    def counting(*args, **kwargs):
        calls[0] += 1
        return original(*args, **kwargs)
    monkeypatch.setattr(owner, name, counting)
    return calls


def test_patched_fact_indexes_list_the_facts_a_fresh_index_does(monkeypatch) -> None:
    import runtime.greedy_timeline as gt

    states, indexes = grown_states(), FactIndexes()
    patches = _counted(monkeypatch, gt, "_patched")
    for state in states:
        got, want = indexes.of(state.facts), fact_index(state.facts)
        assert got.keys() == want.keys()
        assert all(len(got[k]) == len(want[k]) and set(got[k]) == set(want[k]) for k in want)
    assert patches[0] > 0  # the patch path was taken, not only fresh indexes


def test_patched_twin_signatures_are_the_fresh_ones(monkeypatch) -> None:
    model, _ = party()
    states, patched = grown_states(), Twins(model)
    patches = _counted(monkeypatch, Twins, "_patched")
    for state in states:
        assert patched.signatures(state.facts) == Twins(model).signatures(state.facts)
    assert patches[0] > 0  # the patch path was taken, not only fresh signatures


def test_a_ground_atom_holds_by_membership_as_by_solving() -> None:
    """runtime.greedy_deadends' lookup: facts on individuals, data values, positions and classes alike."""
    state = grown_states()[40]
    placed = [f for f in state.facts if f.predicate == AT]  # robots' among them: moved to the positions
    assert any(str(f.args[0].value) in state.world.robots for f in placed)
    some = sorted(state.facts, key=str)[::7]  # every 7th in a fixed order (set order follows the hash seed)
    atoms = [*placed, *some, *(state.positions or ()), m.Atom(P, (A, B)),
             m.Atom(P, (A, m.Const("1", "int")))]
    atoms += [m.Atom(a.predicate, tuple(reversed(a.args))) for a in atoms if len(a.args) == 2]
    assert any(_holds(a, state) for a in atoms) and not all(_holds(a, state) for a in atoms)
    assert all(_holds(a, state) == state.holds(a, {}) for a in atoms)


# ------------------------------------------------------------ matching ----
EX = "http://example.org/t#"
A, B, C = (m.Const(EX + x) for x in "abc")
X, Y = m.Var(EX + "x", EX + "T"), m.Var(EX + "y", EX + "T")
P = EX + "p"
FACTS = frozenset({m.Atom(P, (A, B)), m.Atom(P, (A, C)), m.Atom(P, (B, B)), m.Atom(P, (C, m.Const(1, "int"))),
                   m.Atom(EX + "q", (A,))})


def naive(atom: m.Atom, facts: list[m.Atom], env: dict) -> list[dict]:
    """Argument by argument, a copy per binding: how matching is defined."""
    out = []
    for fact in facts:
        if fact.predicate != atom.predicate or len(fact.args) != len(atom.args):
            continue
        e: dict | None = dict(env)
        for term, value in zip(atom.args, fact.args, strict=True):
            have = term if isinstance(term, m.Const) else e.get(term)  # type: ignore[union-attr]
            if have is None:
                e[term] = value  # type: ignore[index]
            elif not same_value(have, value):
                e = None
                break
        if e is not None:
            out.append(e)
    return out


@pytest.mark.parametrize("args, env", [
    ((X, Y), {}), ((A, Y), {}), ((X, X), {}), ((X, B), {}), ((X, Y), {X: A}), ((X, Y), {X: B, Y: C}),
    ((X, X), {X: B}), ((X, m.Const("1", "string")), {}), ((Y, X), {X: m.Const(1, "int")}),
    ((X, Y), {X: m.Const(1, "int")}),
])
def test_an_atom_matches_the_facts_an_argument_by_argument_unification_does(args, env) -> None:
    """Plain and indexed states (a bound first argument is looked up) give the same solutions, in order."""
    world = m.World()
    atom = m.Atom(P, args)
    plain = State(FACTS, world)
    indexed = IndexedState(FACTS, world, None, {}, fact_index(FACTS))
    want = naive(atom, list(by_predicate(FACTS)[P]), env)
    assert list(solutions(atom, plain, env)) == want
    assert list(solutions(atom, indexed, env)) == want
    assert State(FACTS, world).holds(atom, env) is bool(want)


def _matches(atom: m.Atom, state: State) -> frozenset:
    """What of `state` a condition on `atom` reads: its solutions."""
    return frozenset(frozenset(env.items()) for env in solutions(atom, state, {}))


def _probes(timeline: Timeline) -> list[m.Atom]:
    """Atoms to ask about: every fact of any state but robot placements (ground over individuals), each
    predicate with variables only, and finished(P) for each process P run (any run of it)."""
    facts = {f for t in [0, *timeline.changes(-1, float("inf"))] for f in timeline.state_at(t).facts}
    ground = sorted({f for f in facts if f.predicate != AT}, key=str)
    loose = [m.Atom(p, tuple(m.Var(f"x{i}", "") for i in range(n)))
             for p, n in sorted({(f.predicate, len(f.args)) for f in ground})]
    finished = [m.Atom(m.FINISHED, (m.Const(p),)) for p in sorted({s.process for s in timeline.steps})]
    return ground + loose + finished


def _skips_only_unchanged(timeline: Timeline, atom: m.Atom) -> int:
    """Assert that between the change times changes_touching keeps, the atom's matches stay as they
    were; return how many change times it skipped."""
    every = timeline.changes(-1, float("inf"))
    kept = set(timeline.changes_touching(-1, float("inf"), frozenset([atom])))
    assert kept <= set(every)
    before = _matches(atom, timeline.state_at(0))
    for t in every:
        now = _matches(atom, timeline.state_at(t))
        assert t in kept or now == before, (str(atom), t)
        before = now
    return len(every) - len(kept)


def test_changes_touching_skips_only_times_at_which_the_atoms_facts_stay() -> None:
    model, _ = party()
    timeline = Timeline(model, party_steps())
    skipped = [_skips_only_unchanged(timeline, atom) for atom in _probes(timeline)]
    assert len(skipped) > 50 and sum(skipped) > 0  # it does leave times out: the check can fail
    robot = next(iter(model.world.robots))
    at = m.Atom(AT, (m.Const(robot), m.Var("where", "")))  # robots move with any drive: every change
    assert timeline.changes_touching(-1, 1e9, frozenset([at])) == timeline.changes(-1, 1e9)


@pytest.mark.parametrize("cut", [0, 1, 14, 28])
def test_an_extension_adds_its_steps_to_the_change_index_of_its_base(cut: int) -> None:
    model, _ = party()
    steps = party_steps()
    base = Timeline(model, steps[:cut])
    base.change_index()
    grown, fresh = base.extended(steps[cut:]).change_index(), Timeline(model, steps).change_index()
    for table in ("exact", "loose", "any_of"):
        got, want = getattr(grown, table), getattr(fresh, table)
        assert {k: sorted(v) for k, v in got.items()} == {k: sorted(v) for k, v in want.items()}


def test_a_grown_timeline_indexes_the_changes_a_fresh_one_does() -> None:
    model, _ = party()
    timeline = GrowingTimeline(model, ())
    timeline.change_index()
    for step in sorted(party_steps(), key=lambda s: s.start):
        timeline = timeline.extend(step)
    fresh = Timeline(model, timeline.steps)
    for atom in _probes(fresh):
        assert timeline.changes_touching(-1, 1e9, frozenset([atom])) == \
            fresh.changes_touching(-1, 1e9, frozenset([atom])), str(atom)


def test_guards_equal_up_to_renaming_share_their_verdicts_and_no_others() -> None:
    """The interpreter remembers a condition's verdict per state for the condition up to renaming its
    variables (the same guard in every run of a composite): a repeated variable, another predicate or
    another bound value must make another question."""
    from runtime.program import Ctx, build_static

    model, _ = party()
    ctx = Ctx(build_static(model), Timeline(model, ()))
    x, y, z = (m.Var(f"{CP}{n}", "") for n in "xyz")
    a, b = m.Const(f"{CP}AMIGO"), m.Const(f"{CP}PICO")

    def asked(*args: m.Term, pred: str = "holding", bound: tuple = ()) -> int:
        return ctx._question(m.Not(m.Atom(f"{CP}{pred}", args)), frozenset(bound))[0]

    assert asked(x, y) == asked(y, z) == asked(z, x)
    assert asked(x, y, bound=((x, a),)) == asked(y, z, bound=((y, a),))
    assert len({asked(x, y), asked(x, x), asked(x, y, pred="onTray"), asked(x, y, bound=((x, a),)),
                asked(x, y, bound=((x, b),)), asked(x, y, bound=((y, a),))}) == 6


def test_a_guard_tested_before_now_answers_as_testing_every_change_does() -> None:
    """holds_before_now finds the changes after which a guard turns `expect` once per question up to
    renaming (runtime.program Ctx._turns); it must answer as a test at t and at every change up to now."""
    from runtime.program import Bindings, Ctx, build_static

    model, _ = party()
    steps = party_steps()
    timeline = Timeline(model, steps)
    ends = sorted({s.end for s in steps})
    x, y = m.Var(f"{CP}x", ""), m.Var(f"{CP}y", "")
    robots = [m.Const(r) for r in sorted(model.world.robots)]
    conds = [m.Not(m.Atom(f"{CP}holding", (x, y))), m.Atom(f"{CP}holding", (x, y)),
             m.Not(m.Atom(f"{CP}SpottedDrink", (y,)))]
    envs = [Bindings(), *(Bindings({(x, r)}) for r in robots)]
    answers = set()
    for now in ends[::7]:
        ctx = Ctx(build_static(model), timeline, now=now)
        for cond in conds:
            for env in envs:
                for expect in (True, False):
                    for t in [0, *ends[::5]]:
                        if t > now:
                            continue
                        want = any(timeline.state_at(u).holds(cond, dict(env)) == expect  # no memo
                                   for u in [t, *timeline.changes(t, now)])
                        assert ctx.holds_before_now(cond, t, env, expect) == want, (cond, env, t, now)
                        answers.add(want)
    assert answers == {True, False}
