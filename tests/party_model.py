"""The default cocktail party loaded once per test session, and a helper to list what a construct performs."""

from __future__ import annotations

import functools
from pathlib import Path

from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal

PARTY = Path(__file__).resolve().parents[1] / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"


@functools.cache
def party() -> tuple[m.ProcessModel, m.Goal]:
    """The party's model and its default goal (CocktailParty); cached: the loader takes ~0.3 s."""
    model = load([PARTY])
    return model, resolve_goal(model, None)


def performed(c: m.Construct | None) -> list[str]:
    """Local names of the processes the Performs under `c` name, in walk order."""
    return [] if c is None else [x.process.rsplit("#", 1)[-1] for x in m.walk(c) if isinstance(x, m.Perform)]
