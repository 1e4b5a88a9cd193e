"""Dead-end readings of a remaining program (runtime.deadends), on the cocktail party's processes."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from compiler import model as m
from compiler.load import load
from runtime.deadends import dead_end, situation

PARTY = Path(__file__).resolve().parents[1] / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"


@functools.cache
def party() -> m.ProcessModel:
    return load([PARTY])


def perform(process: str, **args: str) -> m.Perform:
    """A Perform of party process `process`; `args` bind inputs by their suffix (robot=AMIGO)."""
    return m.Perform(f"{CP}test_{process}", CP + process,
                     tuple((f"{CP}{process}_{k}", m.Const(CP + v)) for k, v in args.items()))


def hand_over(drink: str, kind: str = "cola") -> m.Perform:
    return perform("HandOver", robot="AMIGO", drink=drink, kind=kind, guest="guest_1", location="serve_1")


def pick(drink: str, location: str = "bar") -> m.Perform:
    return perform("PickUp", robot="AMIGO", drink=drink, location=location)


DEAD = [
    hand_over("empty_1"),  # static: an empty has no kind
    hand_over("water_1", "cola"),  # static: water is no cola
    hand_over("cola_1"),  # nobody holds cola_1 and no later step picks it up
    m.Sequence("s", (pick("cola_1"), hand_over("empty_1"))),
    m.Choice("c", (hand_over("empty_1"), hand_over("empty_2"))),
    m.RepeatUntil("u", body=hand_over("empty_1")),
    pick("cola_1", "fridge"),  # cola_1 stands at the bar, and only Dispose puts cans down
]
LIVE = [
    pick("cola_1"),
    m.Sequence("s", (pick("cola_1"), hand_over("cola_1"))),
    m.SplitJoin("j", (hand_over("cola_1"), pick("cola_1"))),  # the relaxation ignores order
    m.Choice("c", (hand_over("empty_1"), m.Sequence("s", (pick("cola_1"), hand_over("cola_1"))))),
    m.IfThenElse("i", then=hand_over("empty_1")),  # the empty else-branch can always be taken
    m.RepeatWhile("w", body=hand_over("empty_1")),  # may run zero times
    None,
]


@pytest.mark.parametrize("construct", DEAD, ids=range(len(DEAD)))
def test_dead_readings_are_found(construct: m.Construct) -> None:
    assert dead_end(situation(party()), construct)


@pytest.mark.parametrize("construct", LIVE, ids=range(len(LIVE)))
def test_live_readings_are_kept(construct: m.Construct | None) -> None:
    assert not dead_end(situation(party()), construct)


def test_a_held_can_may_be_handed_over_without_picking_it_up() -> None:
    holding = m.Atom(CP + "holding", (m.Const(CP + "AMIGO"), m.Const(CP + "cola_1")))
    facts = frozenset(party().world.facts | {holding})
    assert not dead_end(situation(party(), facts), hand_over("cola_1"))
    assert dead_end(situation(party(), facts), hand_over("cola_3"))


def test_a_composite_still_to_come_may_bring_the_fact_about() -> None:
    """CleanupDrink(empty_1) picks empty_1 up: a Dispose of it may follow; of empty_2 it may not."""
    cleanup = m.Perform(CP + "test_cleanup", CP + "CleanupDrink",
                        ((CP + "CleanupDrink_drink", m.Const(CP + "empty_1")),))
    dispose = {d: perform("Dispose", robot="AMIGO", drink=d, location="bin") for d in ("empty_1", "empty_2")}
    sit = situation(party())
    assert not dead_end(sit, m.Sequence("s", (cleanup, dispose["empty_1"])))
    assert dead_end(sit, m.Sequence("s", (cleanup, dispose["empty_2"])))


def test_a_robot_must_be_able_to_reach_where_a_step_needs_it() -> None:
    """PlaceOnTray at the bar needs PICO there: only a later travelling step of PICO (or anyone) brings it."""
    held = m.Atom(CP + "holding", (m.Const(CP + "AMIGO"), m.Const(CP + "cola_1")))
    sit = situation(party(), frozenset(party().world.facts | {held}))
    load = perform("PlaceOnTray", robot="AMIGO", carrier="PICO", drink="cola_1", location="bar")
    come = {who: perform("DriveTo", robot=who, location="bar") for who in ("AMIGO", "PICO")}
    assert dead_end(sit, load)  # both robots stand at the dock
    assert dead_end(sit, m.SplitJoin("j", (come["AMIGO"], load)))  # PICO still is not at the bar
    assert not dead_end(sit, m.SplitJoin("j", (come["AMIGO"], come["PICO"], load)))


def test_an_unchosen_robot_travels_only_as_a_capable_one() -> None:
    """CleanupDrink's PickUp needs an arm: it never brings PICO (a tray robot) to the bar; FindGuest may."""
    held = m.Atom(CP + "holding", (m.Const(CP + "AMIGO"), m.Const(CP + "cola_1")))
    sit = situation(party(), frozenset(party().world.facts | {held}))
    load = perform("PlaceOnTray", robot="AMIGO", carrier="PICO", drink="cola_1", location="bar")
    come = perform("DriveTo", robot="AMIGO", location="bar")
    cleanup = m.Perform(CP + "test_cleanup", CP + "CleanupDrink",
                        ((CP + "CleanupDrink_drink", m.Const(CP + "empty_1")),))
    anyone = m.Perform(CP + "test_drive", CP + "DriveTo", ())
    assert dead_end(sit, m.SplitJoin("j", (come, cleanup, load)))
    assert not dead_end(sit, m.SplitJoin("j", (come, anyone, load)))
