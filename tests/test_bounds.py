"""Makespan lower bound and cheap no-plan checks, on models built in Python and the catalogue."""

import json
import math
from pathlib import Path

import pytest
from builders import EX, OP, action, default_world, perform, sequence_of_two, single_model

from compiler import model as m
from compiler.world import AT
from runtime.bound_tours import tour_ticks
from runtime.bounds import lower_bound
from runtime.feasibility import no_plan_reason


def test_sequence_bound_is_the_sum_of_fixed_durations() -> None:
    model, goal = sequence_of_two()
    bound = lower_bound(model, goal)
    assert (bound.ticks, bound.chain, bound.work) == (200, 200, 200)  # the second starts at 10 s or later


def test_work_bound_shares_work_among_robots() -> None:
    acts = [action("A1"), action("A2", 5)]
    body = lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1"), perform(a[1], "p2"), perform(a[0], "p3")))  # noqa: E731
    model, goal = single_model(body, acts, robots=1)
    assert lower_bound(model, goal).ticks == 250  # one robot does all 25 s
    model, goal = single_model(body, acts, robots=2)
    bound = lower_bound(model, goal)
    # steps are not cut in parts: A1 and A2 on one robot, A1 on the other
    assert (bound.ticks, bound.term) == (150, "split")


def test_travel_from_start_bounds_a_driving_step() -> None:
    go = action("Go", 2, requires=("Base",), travel=True)
    model, goal = single_model(lambda a: perform(a[0], "p1", to=m.Const(EX + "far")), [go])
    assert lower_bound(model, goal).ticks == 40 + 20  # 4 m at 1 m/s, then 2 s


def test_choice_takes_the_cheaper_branch_and_split_successors_do_not_wait() -> None:
    acts = [action("Long", 30), action("Short", 5), action("After", 1)]
    choice = lambda a: m.Choice(EX + "c", (perform(a[0], "p1"), perform(a[1], "p2")))  # noqa: E731
    model, goal = single_model(choice, acts)
    assert lower_bound(model, goal).chain == 50
    split_then = lambda a: m.Sequence(EX + "s", (m.Split(EX + "sp", (perform(a[0], "p1"),)), perform(a[2], "p3")))  # noqa: E731,E501
    model, goal = single_model(split_then, acts)
    assert lower_bound(model, goal).chain == 300  # the Split child, not 300 + 10


def test_what_follows_a_part_waits_for_no_split_branch_nested_in_it() -> None:
    acts = [action("Long", 30), action("Short", 1), action("After", 1)]
    body = lambda a: m.Sequence(EX + "outer", (m.Sequence(EX + "inner", (  # noqa: E731
        m.Split(EX + "sp", (perform(a[0], "l"),)), perform(a[1], "s"))), perform(a[2], "t")))
    model, goal = single_model(body, acts)
    bound = lower_bound(model, goal)
    # After follows the inner Sequence once Short ends (1 s + 1 s); the goal still waits for Long (30 s)
    assert (bound.ticks, bound.chain) == (300, 300)


def test_a_visit_a_nested_split_released_comes_before_no_later_visit() -> None:
    go = action("Go", 2, requires=("Arm",), travel=True)  # only AMIGO has arms
    body = lambda a: m.Sequence(EX + "outer", (m.Sequence(EX + "inner", (  # noqa: E731
        m.Split(EX + "sp", (perform(a[0], "p1", to=m.Const(EX + "far")),)),)),
        perform(a[0], "p2", to=m.Const(EX + "near"))))
    model, goal = single_model(body, [go])
    # AMIGO may go near (3 m) before far (5 m on): 2 x 2 s and 8 m; far first would take 4 m + 5 m
    assert lower_bound(model, goal).ticks == 40 + 80


def test_a_robot_that_must_drive_to_two_places_pays_the_travel_between_them() -> None:
    go = action("Go", 2, requires=("Arm",), travel=True)  # only AMIGO has arms
    both = lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1", to=m.Const(EX + "near")),  # noqa: E731
                                             perform(a[0], "p2", to=m.Const(EX + "far"))))
    model, goal = single_model(both, [go])
    bound = lower_bound(model, goal)
    # 2 x 2 s of work plus the shortest walk start-near (3 m) -near-far (5 m): the best plan, 12 s
    assert (bound.chain, bound.work) == (60, 40 + 80)


def test_arm_steps_share_the_robots_arms_but_never_overlap_its_drives() -> None:
    load, go = action("Load", 5, requires=("Arm",)), action("Go", 2, requires=("Arm",), travel=True)
    body = lambda a: m.SplitJoin(EX + "sj", tuple(perform(a[0], f"l{i}") for i in range(4))  # noqa: E731
                                 + (perform(a[1], "g", to=m.Const(EX + "near")),))
    model, goal = single_model(body, [load, go])
    # AMIGO loads two at a time (2 x 5 s) and drives to `near` (3 m + 2 s): exactly the best plan
    assert lower_bound(model, goal).ticks == 100 + 30 + 20


def test_each_way_through_choices_keeps_the_places_it_drives_to() -> None:
    go = action("Go", 2, requires=("Arm",), travel=True)
    pick = lambda a, i: m.Choice(EX + f"c{i}", (perform(a[0], f"n{i}", to=m.Const(EX + "near")),  # noqa: E731
                                                perform(a[0], f"f{i}", to=m.Const(EX + "far"))))
    model, goal = single_model(lambda a: m.SplitJoin(EX + "sj", (pick(a, 1), pick(a, 2))), [go])
    # every way drives AMIGO somewhere: near twice is best (3 m, 2 s, 2 s), which the bound meets
    assert lower_bound(model, goal).ticks == 30 + 40


def test_a_robot_walks_through_its_visits_in_the_order_of_a_sequence() -> None:
    go = action("Go", 2, requires=("Arm",), travel=True)  # only AMIGO has arms
    body = lambda a: m.Sequence(EX + "s", (perform(a[0], "p1", to=m.Const(EX + "far")),  # noqa: E731
                                           perform(a[0], "p2", to=m.Const(EX + "near"))))
    model, goal = single_model(body, [go])
    # far first (4 m), then near (5 m): the best plan; the shortest walk in any order (near, far) is 8 m
    assert lower_bound(model, goal).ticks == 40 + 20 + 50 + 20


def _drives_of_one_robot(first) -> tuple[m.ProcessModel, m.Goal]:
    """Sequence(first(go far, wait), go near): every Go on one robot variable (any robot, 1 m/s)."""
    go, wait = action("Go", 2, travel=True), action("Wait", 1)
    who = m.Var(EX + "who", OP + "Robot")
    far = perform(go, "p1", to=m.Const(EX + "far"), robot=who)
    body = lambda a: m.Sequence(EX + "s", (first(far, perform(wait, "w", robot=who)),  # noqa: E731
                                           perform(go, "p2", to=m.Const(EX + "near"), robot=who)))
    return single_model(body, [go, wait])


@pytest.mark.parametrize("first, chain", [
    (lambda far, wait: far, 40 + 20 + 50 + 20),  # far (4 m), then the 5 m from far to near
    (lambda far, wait: m.SplitJoin(EX + "sj", (far, wait)), 40 + 20 + 50 + 20),  # the join waits for far
    (lambda far, wait: m.Choice(EX + "c", (far, wait)), 30 + 20),  # it may only wait: near from the start
    (lambda far, wait: m.Split(EX + "sp", (far,)), 40 + 20),  # near may come first; the goal waits for far
    (lambda far, wait: m.AnyOrder(EX + "ao", (m.Sequence(EX + "fw", (far, wait)), wait)), 40 + 20 + 10
     + 20),  # far and its wait, then near from anywhere: an Any-Order keeps its drives to itself
])
def test_a_step_waits_for_its_robots_drive_from_where_its_last_sure_drive_left_it(first, chain: int) -> None:
    model, goal = _drives_of_one_robot(first)
    assert lower_bound(model, goal).chain == chain


def test_too_many_fillings_are_shared_by_water_filling_among_the_robots_that_can() -> None:
    from builders import AMIGO_KIT, location, robot

    grab = action("Grab", 3, requires=("Arm",), travel=True)  # the whole robot, at a spot by the start
    body = lambda a: m.SplitJoin(EX + "sj", tuple(perform(a[0], f"g{i}", to=m.Const(EX + f"spot{i}"))  # noqa: E731
                                                  for i in range(9)))
    model, goal = single_model(body, [grab])
    for i in range(9):
        spot = location(f"spot{i}", 0, 0)
        model.world.locations[spot.uri] = spot
    twin = robot("AMIGO2", AMIGO_KIT)
    model.world.robots[twin.uri] = twin
    # 2^9 fillings are too many to time one by one; only the two arm robots can grab: 27 s over two
    # (all bodies over all three robots: 9 s); the best plan grabs 5 times on one robot, 15 s
    bound = lower_bound(model, goal)
    assert (bound.ticks, bound.term) == (135, "share")


@pytest.mark.parametrize("visits, before, ticks", [
    ({"a": {"far"}, "b": {"near"}}, {("a", "b")}, 40 + 50),  # far, then near
    ({"a": {"far"}, "b": {"near"}}, set(), 30 + 50),  # either order: near first is shorter
    ({"a": {"far"}, "b": {"near", "far"}}, {("a", "b")}, 40),  # the second visit is made where the first is
    ({"a": {"near"}, "b": {"start"}}, {("a", "b")}, 30 + 30),  # the start counts only after `a`: back again
    ({"a": {"near"}, "b": {"far"}}, {("a", "b"), ("b", "a")}, None),  # no order fits: left to the caller
    ({}, set(), 0),
])
def test_ordered_walk_makes_each_visit_after_those_before_it(visits: dict, before: set, ticks) -> None:
    from runtime.bound_walks import ordered_walk_ticks

    world = default_world(1)
    amigo = next(iter(world.robots.values()))
    groups = {v: frozenset(EX + p for p in g) for v, g in visits.items()}
    assert ordered_walk_ticks(world, amigo, groups, before) == ticks


@pytest.mark.parametrize("caps, ticks", [
    ({"near": 1, "far": 1}, 30 + 50),  # two pick-ups, one can at each place: both places
    ({"near": 2, "far": 1}, 30),  # both cans near
    ({"near": 1, "far": 0}, 30),  # two pick-ups where only one can stands: no way, so no place is added
])
def test_visits_beyond_a_places_capacity_go_to_several_places(caps: dict[str, int], ticks: int) -> None:
    from runtime.bound_walks import ordered_walk_ticks

    world = default_world(1)
    amigo = next(iter(world.robots.values()))
    group = frozenset({EX + "near", EX + "far"})
    capacity = tuple(sorted((EX + p, c) for p, c in caps.items()))
    both = {"a": capacity, "b": capacity}
    assert ordered_walk_ticks(world, amigo, {"a": group, "b": group}, set(), both) == ticks


def test_a_pick_up_runs_at_a_place_at_most_once_per_can_standing_there() -> None:
    from compiler.load import load
    from runtime.bound_places import Places

    model = load([PARTY])
    pick = model.process(PARTY_NS + "PickUp")
    args = {p.uri: p.var for p in pick.parameters}
    drink = m.Var(PARTY_NS + "ServeByArm_drink", PARTY_NS + "FullDrink")
    assert Places(model).capacity(pick, {**args, PARTY_NS + "PickUp_drink": drink}) == (
        (PARTY_NS + "bar", 3), (PARTY_NS + "fridge", 3))  # nothing brings a full drink back to storage


def _tray_run(kind: m.Term) -> tuple[m.ProcessModel, m.CompositeProcess, dict[str, m.Term]]:
    """The party model, ServeByTray, and a run's arguments: guest_1, its seat, the given kind."""
    from party_model import party

    model = party()[0]  # loaded once per session
    tray = model.process(PARTY_NS + "ServeByTray")
    args: dict[str, m.Term] = {p.uri: m.Var(p.uri + "@run", p.type) for p in tray.parameters}
    args |= {PARTY_NS + "ServeByTray_kind": kind,
             PARTY_NS + "ServeByTray_guest": m.Const(PARTY_NS + "guest_1"),
             PARTY_NS + "ServeByTray_location": m.Const(PARTY_NS + "serve_1")}
    return model, tray, args


@pytest.mark.parametrize("planned, colas", [(True, 2), (False, 3)])
def test_a_tray_run_picks_a_can_of_the_kind_it_delivers(planned: bool, colas: int) -> None:
    """Deliver needs ofKind(drink, kind), which no effect changes: with the order planned as cola, the
    run's can is one of the four colas, and the bar (two colas, a water) supplies it at most twice."""
    from runtime.bound_kinds import Kinds
    from runtime.bound_places import Places

    order = m.Var(PARTY_NS + "order@guest_1", PARTY_NS + "DrinkKind")
    model, tray, args = _tray_run(order)
    drink = args[PARTY_NS + "ServeByTray_drink"]
    known = {order: m.Const(PARTY_NS + "cola")} if planned else {}
    allowed = Kinds(model).allowed(tray.body, args, "run", known)
    cans = {PARTY_NS + f"cola_{i}" for i in range(1, 5)}
    assert allowed == ({drink: frozenset(cans)} if planned else {})
    places = Places(model)
    places.allowed = allowed
    pick = model.process(PARTY_NS + "PickUp")
    pick_args = {p.uri: p.var for p in pick.parameters} | {PARTY_NS + "PickUp_drink": drink}
    assert dict(places.capacity(pick, pick_args)) == {PARTY_NS + "bar": colas, PARTY_NS + "fridge": colas}


def test_steps_of_a_choice_branch_or_a_while_loop_narrow_nothing() -> None:
    """Only steps every complete run makes count: a Deliver under a Choice or a Repeat-While may not run."""
    from runtime.bound_kinds import Kinds

    model, tray, args = _tray_run(m.Const(PARTY_NS + "cola"))
    kinds = Kinds(model)
    assert kinds.allowed(tray.body, args, "run", {})  # the plain run narrows the can
    for wrap in (lambda b: m.Choice(EX + "c", (b, m.Sequence(EX + "none", ()))),
                 lambda b: m.RepeatWhile(EX + "w", m.TRUE, b)):
        assert kinds.allowed(wrap(tray.body), args, "run", {}) == {}


def test_the_party_bound_counts_only_cans_of_the_planned_kind(tmp_path: Path) -> None:
    """Generated 4x12 party (seed 1): twelve colas, three at each of four storages, among 18 full
    drinks (5 + 5 + 4 + 4). So the arm robots' walks pass every storage: the release term rises from
    1534 ticks (1559 with the spread copies of the storage visit, 1574 with each storage pinned)."""
    from compiler.generate import generate_party, write_world
    from compiler.load import load
    from compiler.pipeline import resolve_goal
    from runtime.bounds import LowerBound

    world = write_world(generate_party(4, 12, 1), tmp_path).parent
    model = load([world, PARTY])
    assert lower_bound(model, resolve_goal(model, None)) == LowerBound(1574, 620, 1574, "release")


def test_indispensable_places_are_in_every_way_of_spreading_the_drives() -> None:
    """A place is pinned when every set of places holding enough objects contains it (all such sets
    tried by brute force); none when no set holds enough."""
    import itertools

    from hypothesis import given, settings
    from hypothesis import strategies as st

    from runtime.bound_fleet import indispensable

    def check(counts: list[int], drives: int) -> None:
        capacity = tuple((f"p{i}", n) for i, n in enumerate(counts))
        covers = [set(c) for k in range(len(capacity) + 1) for c in itertools.combinations(dict(capacity), k)
                  if sum(dict(capacity)[p] for p in c) >= drives]
        expected = set.intersection(*covers) if covers else set()
        assert indispensable(capacity, drives) == expected
    settings(max_examples=150, deadline=None)(given(st.lists(st.integers(0, 5), max_size=6),
                                                    st.integers(1, 14))(check))()


@pytest.mark.parametrize("counts, drives, pinned, spread", [
    ((3, 3, 3, 3), 12, {"a", "b", "c", "d"}, {}),  # every place: no copies left to spread
    ((5, 5, 4, 4), 12, set(), {"abcd": 3}),  # three places, any three of four
    ((6, 3, 2), 8, {"a"}, {"abc": 2}),  # a and one other
    ((9, 3), 8, {"a"}, {}),  # a alone does, and b alone cannot
    ((4, 4), 4, set(), {}),  # either alone
])
def test_spread_drives_pin_what_they_must_and_spread_the_rest(counts, drives, pinned, spread) -> None:
    from runtime.bound_fleet import spread_visits

    names = "abcd"[:len(counts)]
    robots = frozenset({"r"})
    visit = (frozenset(names), robots)
    got_pinned, got_spread = spread_visits([(visit, tuple(zip(names, counts, strict=True)), drives)])
    assert got_pinned == {(frozenset({p}), robots) for p in pinned}
    assert got_spread == {(frozenset(k), robots): n for k, n in spread.items()}


def _walk_by_brute_force(world, robot, groups: dict[str, frozenset], before: set) -> int | None:
    """The least walk over every order of the visits that keeps `before`, and every choice of places."""
    import functools
    import itertools

    best, leg = None, functools.cache(lambda a, b: world.travel_ticks(robot.uri, a, b))
    for order in itertools.permutations(groups):
        if any(order.index(a) > order.index(b) for a, b in before):
            continue
        for places in itertools.product(*(sorted(groups[v]) for v in order)):
            ticks = sum(leg(a, b) for a, b in zip((robot.location, *places[:-1]), places, strict=True))
            best = ticks if best is None else min(best, ticks)
    return best


def test_ordered_walk_is_the_best_order_of_all() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from runtime.bound_walks import ordered_walk_ticks

    world = default_world(1)
    amigo = next(iter(world.robots.values()))
    place = st.sampled_from([EX + p for p in ("start", "near", "far")])
    groups = st.lists(st.frozensets(place, min_size=1, max_size=2), min_size=1, max_size=4)

    def check(found: list[frozenset], pairs: list[tuple[int, int]]) -> None:
        visits = {f"v{i}": g for i, g in enumerate(found)}
        before = {(f"v{a}", f"v{b}") for a, b in pairs if a < b < len(found)}  # earlier to later: no cycle
        brute = _walk_by_brute_force(world, amigo, visits, before)
        assert ordered_walk_ticks(world, amigo, visits, before) == brute
    pairs = st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), max_size=4)
    settings(max_examples=60, deadline=None)(given(groups, pairs)(check))()


def test_split_is_the_least_busiest_robot_over_all_fillings() -> None:
    import itertools

    from hypothesis import given, settings
    from hypothesis import strategies as st

    from runtime.bound_split import Flexible, Load, split

    robots = ["r1", "r2", "r3"]
    job = st.tuples(st.integers(1, 9), st.frozensets(st.sampled_from(robots), min_size=1))

    def check(own_ticks: list[int], jobs: list[tuple[int, frozenset]]) -> None:
        own = {r: Load(whole=t) for r, t in zip(robots, own_ticks, strict=True)}
        flexible = [Flexible(Load(whole=t), who, i) for i, (t, who) in enumerate(jobs)]
        walk = lambda robot, load, exact: len(load.groups)  # noqa: E731
        best = min(max(own[r].whole + sum(t for (t, _), pick in zip(jobs, fill, strict=True) if pick == r)
                       for r in robots) for fill in itertools.product(*(sorted(who) for _, who in jobs)))
        assert split(own, flexible, walk) == best
    settings(max_examples=60, deadline=None)(given(st.lists(st.integers(0, 9), min_size=3, max_size=3),
                                                   st.lists(job, max_size=5))(check))()


@pytest.mark.parametrize("floors, amount, level", [
    ([10, 50], 20, 30),  # all of it above the lower floor
    ([10, 50], 60, 60),  # 40 up to the higher floor, then 10 each
    ([0, 0, 0], 10, 4),  # ceil(10 / 3)
    ([7], 0, 0),  # nothing to pour
])
def test_water_filling_level(floors: list[int], amount: int, level: int) -> None:
    from runtime.bound_split import fill_level

    assert fill_level(floors, amount) == level


def test_split_reports_only_what_can_change_the_least_over_ways() -> None:
    from runtime.bound_split import Flexible, Load, split

    own = {"r1": Load(whole=50), "r2": Load()}
    jobs = [Flexible(Load(whole=30), frozenset({"r1", "r2"})) for _ in range(2)]
    walk = lambda robot, load, exact: 0  # noqa: E731
    assert split(own, jobs, walk) == 60  # r2 takes both: 60; one each: 80
    assert split(own, jobs, walk, cutoff=55) == 55  # at least the cutoff: no better than a way seen before
    assert split(own, jobs, walk, floor=70) <= 70  # the way's other terms already give more


SEEN = m.Atom(EX + "Seen", (m.Const(EX + "can1"),))


def _look_model(body_of) -> tuple[m.ProcessModel, m.Goal]:
    """Look (5 s) is the only step that makes Seen(can1) true; Wave takes 1 s, Long 30 s."""
    base = action("Look", 5)
    look = m.AtomicProcess(base.uri, base.name, base.parameters, agent=base.agent, duration=base.duration,
                           results=(m.Result(effects=(m.Effect(SEEN),)),))
    return single_model(body_of, [look, action("Wave", 1), action("Long", 30)])


def _loop(a) -> m.RepeatWhile:
    return m.RepeatWhile(EX + "loop", m.Not(SEEN), perform(a[0], "look_in_loop"))


@pytest.mark.parametrize("body_of, ticks", [
    (_loop, 50),  # only its own Look can end the loop: it runs once
    (lambda a: m.Sequence(EX + "s", (perform(a[0], "look"), _loop(a))), 50),  # seen before: may not run
])
def test_a_loop_runs_once_when_only_its_body_can_end_it(body_of, ticks: int) -> None:
    model, goal = _look_model(body_of)
    assert lower_bound(model, goal).ticks == ticks


def _if(a) -> m.IfThenElse:
    return m.IfThenElse(EX + "if", SEEN, perform(a[1], "wave"), perform(a[2], "long"))


@pytest.mark.parametrize("body_of, ticks", [
    (_if, 300),  # nothing makes Seen(can1) true before the test: only the else branch can run
    (lambda a: m.Sequence(EX + "s", (perform(a[0], "look"), _if(a))), 50 + 10),  # Look first: then-branch
])
def test_a_branch_whose_guard_nothing_earlier_makes_true_is_left_out(body_of, ticks: int) -> None:
    model, goal = _look_model(body_of)
    assert lower_bound(model, goal).ticks == ticks


def test_web_services_without_a_robot_run_side_by_side() -> None:
    service = m.AtomicProcess(EX + "Lookup", "Lookup", (), duration=m.Duration(100))
    body = lambda a: m.SplitJoin(EX + "sj", tuple(perform(a[0], f"s{i}") for i in range(3)))  # noqa: E731
    model, goal = single_model(body, [service], robots=1)
    assert lower_bound(model, goal).ticks == 100  # not 300: they hold no robot


@pytest.mark.parametrize("groups, free, ticks", [
    ([{"near", "far"}], False, 30),  # either place will do: the nearer
    ([{"near"}, {"far"}], False, 30 + 50),  # start, near, far
    ([{"near"}, {"far"}], True, 50),  # from anywhere: near to far
    ([{"near"}, {"near", "far"}, {"start"}], False, 30),  # met on the way, or at the start
    ([], False, 0),
])
def test_shortest_walk_meets_every_group_of_places(groups: list[set[str]], free: bool, ticks: int) -> None:
    world = default_world(1)
    amigo = next(iter(world.robots.values()))
    assert tour_ticks(world, amigo, [frozenset(EX + p for p in g) for g in groups], free) == ticks


def test_a_robot_placed_nowhere_starts_where_it_first_drives_to() -> None:
    import dataclasses

    go = action("Go", 2, requires=("Arm",), travel=True)
    both = lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1", to=m.Const(EX + "near")),  # noqa: E731
                                             perform(a[0], "p2", to=m.Const(EX + "far"))))
    model, goal = single_model(both, [go], robots=1)
    amigo = next(iter(model.world.robots.values()))
    model.world.robots[amigo.uri] = dataclasses.replace(amigo, location=None)
    bound = lower_bound(model, goal)
    assert (bound.chain, bound.work) == (20, 40 + 50)  # no drive from `start`; near to far is 5 m


def test_all_robots_together_must_travel_to_every_target() -> None:
    from builders import location

    go = action("Go", 1, requires=("Base",), travel=True)  # both robots can
    places = ("near", "far", "corner")
    body = lambda a: m.SplitJoin(EX + "sj", tuple(perform(a[0], p, to=m.Const(EX + p)) for p in places))  # noqa: E731
    model, goal = single_model(body, [go])
    corner = location("corner", 3, 4)
    model.world.locations[corner.uri] = corner
    # the chain: to the corner (5 m), then 1 s; each Go is one robot's: the best split is the best plan,
    # one robot near then corner (3 m + 1 s + 4 m + 1 s), the other to far (5 m + 1 s)
    bound = lower_bound(model, goal)
    assert (bound.chain, bound.work) == (60, 90)


@pytest.mark.parametrize("shared, ticks", [(True, 200), (False, 100)])
def test_steps_naming_one_robot_variable_run_on_one_robot(shared: bool, ticks: int) -> None:
    who = m.Var(EX + "test_robot", OP + "Robot")  # an input of the goal nobody binds
    body = lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1", **({"robot": who} if shared else {})),  # noqa: E731
                                             perform(a[1], "p2", **({"robot": who} if shared else {}))))
    model, goal = single_model(body, [action(n, 10, requires=("Laser",)) for n in ("Look", "Scan")])
    assert lower_bound(model, goal).ticks == ticks  # each robot has one laser


def _fetch_world() -> tuple[m.AtomicProcess, m.Thing]:
    """Fetch(robot, can, to): drive to where the can is; the can stands at `far`."""
    base = action("Fetch", 1, requires=("Arm",), travel=True)
    can = m.Parameter(EX + "Fetch_can", "can", EX + "Can", m.Role.INPUT)
    at = m.Atom(AT, (can.var, base.parameter(EX + "Fetch_to").var))
    proc = m.AtomicProcess(base.uri, base.name, base.parameters + (can,), at, agent=base.agent,
                           requires=base.requires, duration=base.duration)
    return proc, m.Thing(EX + "can1", "can1", frozenset({EX + "Can"}), EX + "far")


def test_a_precondition_pins_the_travel_target_to_where_the_object_can_be() -> None:
    proc, can = _fetch_world()
    model, goal = single_model(lambda a: perform(a[0], "p1", can=m.Const(can.uri)), [proc])
    model.world.things[can.uri] = can
    assert lower_bound(model, goal).ticks == 40 + 10  # at `far`, not at the robot's start


def _supply_model(uses: int, fill_needs: tuple[str, ...] = ()) -> tuple[m.ProcessModel, m.Goal]:
    """`uses` Use steps each use up full(robot); only Fill (10 s, the whole robot) makes it true."""
    use = action("Use", 1, requires=("Arm",))
    full = m.Atom(EX + "full", (use.parameter(EX + "Use_robot").var,))
    used_up = (m.Result(effects=(m.Effect(full, False),)),)
    use = m.AtomicProcess(use.uri, use.name, use.parameters, full, used_up, agent=use.agent,
                          requires=use.requires, duration=use.duration)
    fill = action("Fill", 10, requires=fill_needs)
    filled = m.Atom(EX + "full", (fill.parameter(EX + "Fill_robot").var,))
    fill = m.AtomicProcess(fill.uri, fill.name, fill.parameters, agent=fill.agent, duration=fill.duration,
                           requires=fill.requires, results=(m.Result(effects=(m.Effect(filled),)),))
    wave = action("Wave", 1)

    def body(a):
        choice = lambda i: m.Choice(EX + f"c{i}", (perform(a[1], f"f{i}"), perform(a[2], f"w{i}")))  # noqa: E731
        steps = [m.Sequence(EX + f"s{i}", (choice(i), perform(a[0], f"u{i}"))) for i in range(uses)]
        return m.SplitJoin(EX + "all", tuple(steps))
    return single_model(body, [use, fill, wave], robots=1)


@pytest.mark.parametrize("uses", [1, 2, 3])
def test_every_use_of_a_used_up_fact_needs_a_producer_step(uses: int) -> None:
    model, goal = _supply_model(uses)
    # a Choice lets each Fill be skipped, but each Use needs a fresh full(AMIGO): Fill, Use, Fill, Use, ...
    # plus each Use's 1 s on one of AMIGO's two arms, never while a Fill holds all of it
    assert lower_bound(model, goal).work == uses * (100 + 5)


@pytest.mark.parametrize("uses", [2, 4])
def test_producers_are_counted_when_several_robots_can_make_the_fact(uses: int) -> None:
    from builders import AMIGO_KIT, robot

    model, goal = _supply_model(uses, fill_needs=("Arm",))
    twin = robot("AMIGO2", AMIGO_KIT)
    model.world.robots = {r.uri: r for r in [next(iter(model.world.robots.values())), twin]}
    # a Fill (10 s) per Use (1 s), all on the four arms of two arm robots
    assert lower_bound(model, goal).work == math.ceil(uses * (100 + 10) / 4)


@pytest.mark.parametrize(
    "robots, requires, reason",
    [
        (0, (), "no robots in the world"),
        (1, ("Tray",), "no robot has capability Tray needed by Pick"),
        (2, ("Tray",), ""),
        (2, ("Arm", "Tray"), "no robot has capabilities Arm and Tray needed by Pick"),
    ],
)
def test_no_plan_reasons(robots: int, requires: tuple, reason: str) -> None:
    model, goal = single_model(lambda a: perform(a[0], "p1"), [action("Pick", requires=requires)], robots)
    assert no_plan_reason(model, goal) == reason


def test_a_bound_robot_missing_from_the_world_is_named() -> None:
    proc = action("AskOrder")
    model, goal = single_model(lambda a: perform(a[0], "p1", robot=m.Const(EX + "PICO")), [proc], robots=1)
    assert no_plan_reason(model, goal) == "robot PICO needed by AskOrder is not in the world"


def test_choice_with_one_feasible_branch_needs_search() -> None:
    acts = [action("Pick", requires=("Tray",)), action("Wave")]
    body = lambda a: m.Choice(EX + "c", (perform(a[0], "p1"), perform(a[1], "p2")))  # noqa: E731
    model, goal = single_model(body, acts, 1)
    assert no_plan_reason(model, goal) == ""


def test_missing_object_class_is_named() -> None:
    proc = action("TakeOrder")
    where = m.Parameter(EX + "TakeOrder_at", "at", EX + "OrderLocation", m.Role.INPUT)
    proc = m.AtomicProcess(proc.uri, proc.name, proc.parameters + (where,), agent=proc.agent)
    model, goal = single_model(lambda a: perform(a[0], "p1"), [proc])
    assert no_plan_reason(model, goal) == "no object of class OrderLocation needed by TakeOrder"
    model.world = default_world()
    bar = m.Location(EX + "bar", "bar", frozenset({EX + "OrderLocation"}), (1, 1))
    model.world.locations[bar.uri] = bar
    assert no_plan_reason(model, goal) == ""


CATALOGUE = Path(__file__).resolve().parent.parent / "domains" / "catalogue"
KNOWN_OPTIMA = {p.name: json.loads((p / "expected.json").read_text()) for p in sorted(CATALOGUE.iterdir())
                if (p / "expected.json").exists()
                and json.loads((p / "expected.json").read_text()).get("makespan_s") is not None}


LOOSE = {"C3": 13.0}  # two robots, two order locations: who goes where is a real search


@pytest.mark.parametrize("folder", sorted(KNOWN_OPTIMA))
def test_bound_meets_the_seed_optimum_and_never_exceeds_it(folder: str) -> None:
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    expected = KNOWN_OPTIMA[folder]
    model = load([CATALOGUE / folder])
    bound = lower_bound(model, resolve_goal(model, expected["goal"]))
    assert bound.ticks * model.world.tick <= expected["makespan_s"] + 1e-9
    assert bound.ticks * model.world.tick == pytest.approx(LOOSE.get(folder, expected["makespan_s"]))


VALID_PLANS = sorted(CATALOGUE.glob("*/plans/valid-*.plan"))
PARTY = Path(__file__).resolve().parent.parent / "domains" / "cocktail_party"
PARTY_NS = "http://owlsplan.org/domains/cocktail_party#"
PARTY_PLANS = sorted((Path(__file__).resolve().parent / "data" / "party").glob("valid-*.plan"))


def _bound_and_makespan(folder: Path, plan_file: Path) -> tuple[int, int]:
    """The lower bound of a folder's default goal and the makespan of a plan file the validator accepts."""
    from compiler.pipeline import compile_files
    from runtime.external import read_plan_file
    from runtime.validate import validate

    comp = compile_files([folder], encoding="htn")
    plan = read_plan_file(plan_file, comp.compiled)
    assert validate(plan, comp.model, comp.goal).ok, plan_file
    return lower_bound(comp.model, comp.goal).ticks, plan.makespan


@pytest.mark.parametrize("plan_file", VALID_PLANS + PARTY_PLANS, ids=lambda p: p.stem)
def test_bound_never_exceeds_a_valid_plan(plan_file: Path) -> None:
    folder = PARTY if plan_file in PARTY_PLANS else plan_file.parents[1]
    bound, makespan = _bound_and_makespan(folder, plan_file)
    assert bound <= makespan


def test_party_bound_splits_the_work_anyone_can_do_and_walks_in_order() -> None:
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    model = load([PARTY])
    bound = lower_bound(model, resolve_goal(model, None))
    # the least way serves every guest by tray: AMIGO, the only arm robot, picks 6 drinks, disposes of 2
    # and loads 4 on its two arms (80 s); PICO drives to a storage location and delivers, 4 times (24 s).
    # Someone takes the 4 orders (15 s each) and spots the 2 empties (5 s each): at best AMIGO spots both,
    # 90 s and a 32.6 s walk from the dock in Sequence order (a table before the bin) through the bar and
    # the fridge (4 full drinks to pick, 3 at each). A way that hands a drink over without its own PickUp
    # (ServeByArm picks up only when not holding) still visits a storage before the seat
    assert (bound.work, bound.term) == (1226, "split")
    assert bound.work > 1120  # the bound before the split: AMIGO alone


def test_a_hand_over_needs_its_robot_at_a_drinks_storage_before() -> None:
    from compiler.load import load
    from runtime.bound_places import Places
    from runtime.bound_sources import source_places
    from runtime.bound_supply import supplies

    model = load([PARTY])
    hand = model.process(PARTY_NS + "HandOver")
    args = {p.uri: p.var for p in hand.parameters}
    args[PARTY_NS + "HandOver_drink"] = m.Var(PARTY_NS + "ServeByArm_drink", PARTY_NS + "FullDrink")
    storage = ((PARTY_NS + "bar", 3), (PARTY_NS + "fridge", 3))
    # only PickUp makes holding true, driving its own robot to where a full drink stands
    assert source_places(model, Places(model), supplies(model), hand, args) == [
        (frozenset(p for p, _ in storage), storage)]
    deliver = model.process(PARTY_NS + "Deliver")  # uses up onTray, which PlaceOnTray makes without a drive
    assert source_places(model, Places(model), supplies(model), deliver, {}) == []


BIG_PLANS = {"party-s1-robots8-guests30__greedy"}  # validating 8 robots x 30 guests takes a minute
BOUND_PLANS = [pytest.param(p, marks=pytest.mark.slow) if p.stem in BIG_PLANS else p
               for p in sorted((Path(__file__).resolve().parent / "data" / "bounds").glob("*.json"))]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The model, goal and bound of a generated instance (or a folder of the repository), made once."""
    from compiler.generate import create_family
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    cache: dict[tuple, tuple] = {}

    def instance(doc: dict) -> tuple:
        key = (doc["folder"],) if "folder" in doc else (doc["family"], doc["seed"],
                                                         tuple(sorted(doc["params"].items())))
        if key not in cache:
            if "folder" in doc:
                model = load([Path(__file__).resolve().parent.parent / doc["folder"]])
            else:
                folder = tmp_path_factory.mktemp(doc["family"])
                model = load(create_family(doc["family"]).write(folder, doc["seed"], **doc["params"]))
            goal = resolve_goal(model, None)
            cache[key] = (model, goal, lower_bound(model, goal))
        return cache[key]
    return instance


def _stored_plan(doc: dict):
    """A plan stored by step (start, duration, process, robot, [param, value, datatype] args)."""
    from runtime.plan import Plan, PlanStep

    steps = [PlanStep(s["start"], s["duration"], s["process"],
                      tuple((uri, m.Const(value, dt)) for uri, value, dt in s["args"]), s["robot"])
             for s in doc["steps"]]
    return Plan(steps, doc["tick"])


@pytest.mark.parametrize("plan_file", BOUND_PLANS, ids=lambda p: p.stem)
def test_bound_never_exceeds_a_planners_plan_on_a_generated_instance(plan_file: Path, generated) -> None:
    from runtime.validate import validate

    doc = json.loads(plan_file.read_text(encoding="utf-8"))
    model, goal, bound = generated(doc)
    plan = _stored_plan(doc)
    assert validate(plan, model, goal).ok and plan.makespan == doc["makespan"]
    assert bound.ticks <= plan.makespan


def _cover_check(parts: list[list[dict]]) -> None:
    """Every way of running all parts needs at least what some kept way needs (what soundness rests on)."""
    import itertools
    from collections import Counter

    from runtime.bound_options import Ways

    ways = Ways()
    for options in parts:
        ways = ways.then(Ways.of([Ways(Counter(o)) for o in options]))
    kept = list(ways)
    for combo in itertools.product(*parts):
        real = sum((Counter(o) for o in combo), Counter())
        assert any(all(real[k] >= v for k, v in w.items()) for w in kept), real


def test_ways_merged_down_still_cover_every_way(monkeypatch) -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    import runtime.bound_options

    monkeypatch.setattr(runtime.bound_options, "MAX_WAYS", 3)  # merge early and often
    option = st.dictionaries(st.sampled_from("abcdefgh"), st.integers(1, 5), max_size=4)
    parts = st.lists(st.lists(option, min_size=1, max_size=3), min_size=1, max_size=6)
    settings(max_examples=60, deadline=None)(given(parts)(_cover_check))()


def _arm_choices(choices: int, apart: float):
    """`choices` Choices between two arm-only grabs (fresh robot variables) at spot i, `apart` * (i + 1) m
    from the start; AMIGO, a twin and PICO."""
    from builders import AMIGO_KIT, location, robot

    grab = action("Grab", 10, requires=("Arm",), travel=True)
    pick = lambda a, i: m.Choice(EX + f"c{i}", tuple(perform(a[0], f"{t}{i}", to=m.Const(EX + f"spot{i}"))  # noqa: E731
                                                     for t in "xy"))
    model, goal = single_model(lambda a: m.SplitJoin(EX + "sj", tuple(pick(a, i) for i in range(choices))),
                               [grab])
    for i in range(choices):
        spot = location(f"spot{i}", apart * (i + 1), 0)
        model.world.locations[spot.uri] = spot
    twin = robot("AMIGO2", AMIGO_KIT)
    model.world.robots[twin.uri] = twin
    return model, goal


@pytest.mark.parametrize("apart, ticks", [
    (0, 400),  # eight 10 s grabs, only the two arm robots: 40 s (bodies over three robots: 26.7 s)
    (1, 440),  # and a tree from the start through spots 1 m apart, 8 m at 1 m/s, over the two: 44 s
])
def test_work_only_some_robots_can_do_is_over_those_robots_even_when_choices_are_merged(
        monkeypatch, apart: float, ticks: int) -> None:
    import runtime.bounds

    monkeypatch.setattr(runtime.bounds, "MAX_DETAIL_STEPS", 0)  # as on a big program
    model, goal = _arm_choices(8, apart)  # 2^8 ways: merged, no way keeps a robot variable's work
    bound = lower_bound(model, goal)
    assert (bound.ticks, bound.term) == (ticks, "classes")


@pytest.mark.parametrize("sets, found", [
    ([{"a"}, {"b"}], [{"a"}, {"b"}, {"a", "b"}]),
    ([{"a", "b"}, {"a"}], [{"a"}, {"a", "b"}]),
    ([{"a"}, {"b"}, {"c"}], [{"a"}, {"b"}, {"c"}, {"a", "b"}, {"a", "c"}, {"b", "c"}, {"a", "b", "c"}]),
])
def test_capable_sets_are_closed_under_union(sets, found) -> None:
    from runtime.bound_classes import unions

    assert unions(frozenset(s) for s in sets) == [frozenset(s) for s in found]


def test_a_set_of_robots_takes_the_busiest_class_of_its_work() -> None:
    from collections import Counter

    from runtime.bound_classes import KEY, LOC, class_ticks

    arms, everyone = frozenset({"a", "b"}), frozenset({"a", "b", "c"})
    work = Counter({(KEY, arms, "Arm"): 100, (KEY, arms, "Camera"): 40, (KEY, everyone, "Arm"): 120,
                    (LOC, arms, "p"): 1})
    # arms: 100 ticks + 30 ticks of travel to p, over two robots; everyone: 120 over three
    assert class_ticks(work, lambda robots, places: 30 if places else 0) == 65


def _classes_against_brute_force(steps: list[tuple[frozenset, int]]) -> None:
    """The classes term of whole-robot steps never exceeds the best assignment's busiest robot."""
    import itertools
    from collections import Counter

    from runtime.bound_classes import charge, class_ticks, unions

    sets, work = unions(s for s, _ in steps), Counter()
    for robots, ticks in steps:
        charge(work, sets, robots, {None: ticks}, None)
    loads = []
    for pick in itertools.product(*(sorted(s) for s, _ in steps)):
        load = Counter()
        for robot, (_, ticks) in zip(pick, steps, strict=True):
            load[robot] += ticks
        loads.append(max(load.values(), default=0))
    best = min(loads, default=0)
    assert class_ticks(work, lambda robots, places: 0) <= best


def test_classes_never_exceed_the_best_assignment() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    capable = st.frozensets(st.sampled_from("abc"), min_size=1)
    steps = st.lists(st.tuples(capable, st.integers(1, 9)), max_size=6)
    settings(max_examples=80, deadline=None)(given(steps)(_classes_against_brute_force))()


@pytest.mark.parametrize("points, paths, ticks", [
    ({"a": (10, 0), "b": (-10, 0)}, 1, 30),  # one walk goes out and back through the root: no star of spokes
    ({"a": (10, 0), "b": (-10, 0)}, 2, 20),
    ({"a": (10, 0), "b": (-10, 0), "c": (0, 10)}, 1, 40),
    ({"a": (10, 0), "b": (-10, 0), "c": (0, 10)}, 3, 30),
    ({}, 2, 0),
])
def test_walks_from_a_root_keep_at_most_two_neighbours_per_place(points: dict, paths: int,
                                                                 ticks: int) -> None:
    from runtime.bound_paths import paths_ticks

    dist = lambda p, q: math.ceil(math.dist(p, q))  # noqa: E731
    xy = list(points.values())
    root = [dist((0, 0), p) for p in xy]
    assert paths_ticks(root, lambda i, j: dist(xy[i], xy[j]), paths) == ticks


def _best_walks(root: dict[str, int], leg, paths: int) -> int:
    """Least total of at most `paths` walks from the root through every place (brute force)."""
    import itertools

    best = math.inf
    for order in itertools.permutations(sorted(root)):
        for cuts in itertools.combinations(range(1, len(order)), min(paths, len(order)) - 1):
            parts = [order[a:b] for a, b in zip((0, *cuts), (*cuts, len(order)), strict=True)]
            walked = sum(root[w[0]] + sum(leg(p, q) for p, q in itertools.pairwise(w)) for w in parts)
            best = min(best, walked)
    return 0 if best == math.inf else best


def test_walk_bound_never_exceeds_the_best_walks_and_never_falls_below_the_spanning_tree() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from runtime.bound_paths import paths_ticks
    from runtime.bound_tours import _grow_tree

    @settings(max_examples=60, deadline=None)
    @given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=1, max_size=6),
           st.integers(1, 3))
    def check(coords: list[tuple[int, int]], paths: int) -> None:
        leg = lambda i, j: math.ceil(math.dist(coords[i], coords[j]))  # noqa: E731
        root = [math.ceil(math.dist((0, 0), xy)) for xy in coords]
        bound = paths_ticks(root, leg, paths)
        spokes = dict(enumerate(root))
        assert _grow_tree(spokes, leg) <= bound <= _best_walks(dict(enumerate(root)), leg, paths)
    check()


def _two_speed_world(speeds: tuple[float, float], spots: list[tuple[int, int]]) -> m.World:
    """AMIGO and PICO at `start` (0, 0) with the given speeds, and places p0, p1, ... at `spots`."""
    import dataclasses

    from builders import location

    world = default_world(2)
    for uri, speed in zip(sorted(world.robots), speeds, strict=True):
        world.robots[uri] = dataclasses.replace(world.robots[uri], speed=speed)
    for i, (x, y) in enumerate(spots):
        world.locations[EX + f"p{i}"] = location(f"p{i}", x, y)
    return world


@pytest.mark.parametrize("visits, ticks", [
    ([("far", "AMIGO"), ("near", "PICO")], 40 + 15),  # each robot its own place, PICO at 2 m/s
    ([("far", "AMIGO PICO"), ("near", "AMIGO PICO")], 15 + 25),  # one path per robot: PICO near, then far
    ([("far", "AMIGO"), ("far", "PICO")], 40 + 20),  # both robots must get there
    ([("far near", "AMIGO")], 30),  # either place will do
])
def test_fleet_makes_each_drive_with_a_robot_able_to_make_it(visits: list, ticks: int) -> None:
    from runtime.bound_fleet import visits_travel_ticks

    world = _two_speed_world((1.0, 2.0), [])
    drives = [(frozenset(EX + p for p in places.split()), frozenset(EX + r for r in robots.split()))
              for places, robots in visits]
    assert visits_travel_ticks(world, drives) == ticks


@pytest.mark.parametrize("robots, spread, ticks", [
    ("AMIGO", 1, 30),  # either place will do: the nearer
    ("AMIGO", 2, 30 + 50),  # both places, one robot: start, near, far
    ("AMIGO", 5, 30 + 50),  # never more places than the group has
])
def test_drives_that_take_away_what_stands_there_spread_over_several_places(robots: str, spread: int,
                                                                           ticks: int) -> None:
    from runtime.bound_fleet import visits_travel_ticks

    drive = (frozenset({EX + "near", EX + "far"}), frozenset(EX + r for r in robots.split()))
    assert visits_travel_ticks(default_world(2), [drive], spread={drive: spread}) == ticks


@pytest.mark.parametrize("drives, places", [(0, 0), (3, 1), (4, 2), (9, 3)])  # 9: more than all hold
def test_drives_need_the_fewest_places_that_hold_enough(drives: int, places: int) -> None:
    from runtime.bound_fleet import places_needed

    assert places_needed((("a", 2), ("b", 3), ("c", 1)), drives) == places


def _best_fleet_walks(world: m.World, drives: list, from_starts: bool = True) -> int:
    """Least total travel over every assignment of drives to able robots, order and place (brute force),
    each robot from its start, or (not `from_starts`) from wherever it stands."""
    import itertools

    best = math.inf
    for owners in itertools.product(*(sorted(robots) for _, robots in drives)):
        total = 0
        for uri in set(owners):
            mine = [places for (places, _), who in zip(drives, owners, strict=True) if who == uri]
            start = [world.robots[uri].location] if from_starts else []
            total += min(sum(world.travel_ticks(uri, a, b) for a, b in itertools.pairwise([*start, *spots]))
                         for order in itertools.permutations(mine)
                         for spots in itertools.product(*(sorted(p) for p in order)))
        best = min(best, total)
    return best


def _never_above_the_best_walks(travel, places: int, from_starts: bool) -> None:
    """`travel(world, drives)` never exceeds `_best_fleet_walks` (hypothesis): AMIGO and PICO at two
    speeds, `places` spots, up to four drives to one of one or two spots each, by able robots."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    spot = st.tuples(st.integers(-6, 6), st.integers(-6, 6))
    robots = st.sets(st.sampled_from([EX + "AMIGO", EX + "PICO"]), min_size=1).map(frozenset)

    @settings(max_examples=60, deadline=None)
    @given(st.tuples(st.sampled_from([1.0, 2.0]), st.sampled_from([1.0, 0.5])),
           st.lists(spot, min_size=places, max_size=places),
           st.lists(st.tuples(st.sets(st.integers(0, places - 1), min_size=1, max_size=2), robots),
                    min_size=1, max_size=4))
    def check(speeds, spots, picks) -> None:
        world = _two_speed_world(speeds, spots)
        drives = [(frozenset(EX + f"p{i}" for i in chosen), who) for chosen, who in picks]
        assert travel(world, drives) <= _best_fleet_walks(world, drives, from_starts)
    check()


def test_fleet_drives_never_exceed_the_best_walks() -> None:
    from runtime.bound_fleet import visits_travel_ticks

    _never_above_the_best_walks(visits_travel_ticks, 3, from_starts=True)


def test_big_party_bound_counts_each_drive_by_a_robot_able_to_make_it(generated) -> None:
    # 4 robots x 12 guests: 480 s of whole-robot work; travel through every drive (arm robots' pick-ups
    # over three storages at their 0.5 m/s) lifts the bound from 139.7 s (plain fleet travel)
    _, _, bound = generated({"family": "party", "seed": 1, "params": {"robots": 4, "guests": 12}})
    assert 1470 <= bound.ticks <= 4255  # the stored greedy plan


def test_big_party_arm_work_starts_once_the_first_order_is_taken(generated) -> None:
    # 4 robots x 12 guests: no arm robot picks up a drink before someone has found a guest and taken the
    # order (20.4 s at the earliest), nor an empty before all are spotted; then each guest's drink takes
    # 10 s of a pick-up and 2.5 s of one of two arms loading a tray (or 15 s with a hand-over), each of
    # the 6 empties 15 s: 240 s over the two arm robots, plus their least travel through the storages
    _, _, bound = generated({"family": "party", "seed": 1, "params": {"robots": 4, "guests": 12}})
    assert bound.term == "release" and 204 + (12 * 125 + 6 * 150) // 2 < bound.ticks


def _grabs_after_a_look(grabs: int, apart: float):
    """Sequence(Look by anyone, 10 s; Split-Join of `grabs` arm-only 10 s grabs at spot i, `apart` * i m
    from the start); AMIGO, a twin and PICO, each grab and the look on a fresh robot variable."""
    from builders import AMIGO_KIT, location, robot

    look, grab = action("Look", 10, requires=("Camera",)), action("Grab", 10, requires=("Arm",), travel=True)
    body = lambda a: m.Sequence(EX + "s", (perform(a[0], "look"), m.SplitJoin(EX + "sj", tuple(  # noqa: E731
        perform(a[1], f"g{i}", to=m.Const(EX + f"spot{i}")) for i in range(grabs)))))
    model, goal = single_model(body, [look, grab])
    for i in range(grabs):
        spot = location(f"spot{i}", apart * i, 0)
        model.world.locations[spot.uri] = spot
    twin = robot("AMIGO2", AMIGO_KIT)
    model.world.robots[twin.uri] = twin
    return model, goal


@pytest.mark.parametrize("apart, ticks", [
    (0, 100 + 1000 // 2),  # no grab before the look ends: 10 s, then 100 s of grabs on two arm robots (best)
    (1, 100 + (1000 + 80) // 2),  # and two walks from anywhere along spots 1 m apart: 9 m less the gap
])
def test_work_only_some_robots_can_do_starts_no_sooner_than_its_first_step_can(apart: float,
                                                                             ticks: int) -> None:
    model, goal = _grabs_after_a_look(10, apart)  # 2^10 fillings of the grabs: too many to split
    bound = lower_bound(model, goal)
    assert (bound.ticks, bound.term) == (ticks, "release")


def _fill_or_grab(choices: int):
    """`choices` Choices between an arm-only 15 s Grab and Sequence(Fill, Use): Fill (10 s, arm robots)
    makes `full` true, which each Use (1 s, PICO's tray) uses up; nothing is full at the start."""
    from builders import AMIGO_KIT, location, robot

    grab, fill = action("Grab", 15, requires=("Arm",), travel=True), action("Fill", 10, requires=("Arm",),
                                                                             travel=True)
    full = m.Atom(EX + "full", ())
    fill = m.AtomicProcess(fill.uri, fill.name, fill.parameters, agent=fill.agent, requires=fill.requires,
                           duration=fill.duration, results=(m.Result(effects=(m.Effect(full),)),))
    use = action("Use", 1, requires=("Tray",))
    used_up = (m.Result(effects=(m.Effect(full, False),)),)
    use = m.AtomicProcess(use.uri, use.name, use.parameters, full, used_up, agent=use.agent,
                          requires=use.requires, duration=use.duration)
    spot = lambda i: m.Const(EX + f"spot{i}")  # noqa: E731
    option = lambda a, i: m.Choice(EX + f"c{i}", (perform(a[0], f"g{i}", to=spot(i)), m.Sequence(  # noqa: E731
        EX + f"s{i}", (perform(a[1], f"f{i}", to=spot(i)), perform(a[2], f"u{i}")))))
    model, goal = single_model(lambda a: m.SplitJoin(EX + "sj", tuple(option(a, i) for i in range(choices))),
                               [grab, fill, use])
    for i in range(choices):
        model.world.locations[EX + f"spot{i}"] = location(f"spot{i}", 0, 0)
    twin = robot("AMIGO2", AMIGO_KIT)
    model.world.robots[twin.uri] = twin
    return model, goal


def test_producers_counted_at_their_uses_stay_when_choices_are_merged(monkeypatch) -> None:
    import runtime.bounds

    monkeypatch.setattr(runtime.bounds, "MAX_DETAIL_STEPS", 0)  # as on a big program
    model, goal = _fill_or_grab(8)  # 2^8 ways merged: a Grab's way and a Use's way keep neither step
    # every choice takes 10 s of an arm robot at least (a Fill for its Use, or a Grab): 80 s over two;
    # the best plan fills four times on each arm robot, then PICO uses the last fill: 41 s
    assert lower_bound(model, goal).ticks == 400


def _grab_then_use(kinds: str) -> tuple[m.ProcessModel, m.Goal]:
    """Per kind k: GrabK (1 s, any robot) drives its robot to a place of class SpotK (spotA 3 m east of the
    start, spotB 4 m north) and makes heldK(robot) true; UseK (1 s, one arm) uses it up after a 10 s Look
    by anyone. Split-Join(Grabs, Sequence(Look, Uses))."""
    from builders import location

    def fact(proc: m.AtomicProcess, kind: str) -> m.Atom:
        return m.Atom(EX + f"held{kind}", (proc.parameter(proc.agent).var,))

    acts = [action("Look", 10, requires=("Camera",))]
    for kind in kinds:
        grab, use = action(f"Grab{kind}", 1, travel=True), action(f"Use{kind}", 1, requires=("Arm",))
        to = m.Parameter(EX + f"Grab{kind}_to", "to", EX + f"Spot{kind}", m.Role.INPUT)
        made = (m.Result(effects=(m.Effect(fact(grab, kind)),)),)
        acts.append(m.AtomicProcess(grab.uri, grab.name, (grab.parameters[0], to), agent=grab.agent,
                                    duration=grab.duration, results=made))
        acts.append(m.AtomicProcess(use.uri, use.name, use.parameters, fact(use, kind),
                                    (m.Result(effects=(m.Effect(fact(use, kind), False),)),), agent=use.agent,
                                    requires=use.requires, duration=use.duration))

    def body(a):
        grabs = [perform(a[1 + 2 * i], f"g{k}") for i, k in enumerate(kinds)]
        uses = m.SplitJoin(EX + "uses", tuple(perform(a[2 + 2 * i], f"u{k}") for i, k in enumerate(kinds)))
        return m.SplitJoin(EX + "all", (*grabs, m.Sequence(EX + "s", (perform(a[0], "look"), uses))))
    model, goal = single_model(body, acts)
    for kind, (x, y) in zip(kinds, ((3, 0), (0, 4)), strict=False):
        spot = location(f"spot{kind}", x, y, EX + f"Spot{kind}")
        model.world.locations[spot.uri] = spot
    return model, goal


def test_a_makers_drive_counts_after_the_release_only_if_no_maker_may_start_sooner() -> None:
    model, goal = _grab_then_use("AB")
    # AMIGO grabs at spotA (3 s + 1 s) and spotB (5 s + 1 s) while PICO looks, then uses both on its two
    # arms: 11 s. Any robot may grab, so those drives may come before the look's end: the chain is the bound
    # (counted from the look's end, AMIGO's walk spotA-spotB made it 16 s)
    assert lower_bound(model, goal).ticks == 110


def _best_free_walks(places: list, leg, paths: int) -> int:
    """Least total of at most `paths` walks, each starting at any place, through every place."""
    return _best_walks(dict.fromkeys(places, 0), leg, paths)


def test_walks_from_anywhere_never_exceed_the_best_and_never_fall_below_the_cut_spanning_tree() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from runtime.bound_fleet import NEVER
    from runtime.bound_paths import _tree_edges, loose_paths_ticks

    @settings(max_examples=80, deadline=None)
    @given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=1, max_size=6),
           st.integers(1, 3))
    def check(coords: list[tuple[int, int]], paths: int) -> None:
        leg = lambda i, j: math.ceil(math.dist(coords[i], coords[j]))  # noqa: E731
        cost = [[leg(i, j) for j in range(len(coords))] for i in range(len(coords))]
        cut = sum(sorted(_tree_edges(cost), reverse=True)[paths - 1:])
        bound = loose_paths_ticks(cost, paths, NEVER)
        assert cut <= bound <= _best_free_walks(list(range(len(coords))), leg, paths)
    check()


@pytest.mark.parametrize("points, paths, least, most", [
    ([(0, 0), (10, 0), (20, 0)], 1, 20, 20),
    ([(0, 0), (10, 0), (30, 0)], 2, 10, 10),  # the longer gap between two walks
    ([(0, 0), (10, 0), (0, 10), (-10, 0)], 1, 31, 35),  # a walk, not a star: above the tree's 30
    ([(0, 0), (10, 0)], 2, 0, 0),
])
def test_walks_from_anywhere_keep_at_most_two_neighbours_per_place(points: list, paths: int, least: int,
                                                                  most: int) -> None:
    from runtime.bound_fleet import NEVER
    from runtime.bound_paths import loose_paths_ticks

    cost = [[math.ceil(math.dist(p, q)) for q in points] for p in points]
    assert least <= loose_paths_ticks(cost, paths, NEVER) <= most


def test_fleet_drives_from_anywhere_never_exceed_the_best_walks() -> None:
    from runtime.bound_fleet import free_paths_ticks

    two_paths = lambda world, drives: free_paths_ticks(world, drives, 2)  # noqa: E731
    _never_above_the_best_walks(two_paths, 4, from_starts=False)
