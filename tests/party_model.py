"""The default cocktail party and aries's stored plan for it, loaded once per test session, and a helper to
list what a construct performs."""

from __future__ import annotations

import functools
import json
from pathlib import Path

from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.journal import step_from
from runtime.plan import Plan

PARTY = Path(__file__).resolve().parents[1] / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"
PARTY_PLAN = Path(__file__).parent / "data" / "improve" / "party_aries.json"


@functools.cache
def party() -> tuple[m.ProcessModel, m.Goal]:
    """The party's model and its default goal (CocktailParty); cached: the loader takes ~0.3 s."""
    model = load([PARTY])
    return model, resolve_goal(model, None)


@functools.cache
def party_plan() -> Plan:
    """aries's first plan for the default party (293.7 s), stored so tests need no planner."""
    doc = json.loads(PARTY_PLAN.read_text(encoding="utf-8"))
    return Plan([step_from(s) for s in doc["steps"]], doc["tick"], doc["encoding"], doc["planner"])


def performed(c: m.Construct | None) -> list[str]:
    """Local names of the processes the Performs under `c` name, in walk order."""
    return [] if c is None else [x.process.rsplit("#", 1)[-1] for x in m.walk(c) if isinstance(x, m.Perform)]
