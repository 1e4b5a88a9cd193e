"""Named benchmark suites (`owlsplan bench --suite NAME`): fixed matrices anyone can rerun.

A suite lists instances and planner/encoding pairs rather than a full grid,
so it stays small; its cells are built by batch.matrix like any grid's, with
unsupported pairs kept as n/a.
"""

from __future__ import annotations

from dataclasses import dataclass

from batch.matrix import DEFAULT_MEMORY_MB, NO_ENCODING, Cell, Instance, place_cell
from batch.pseudo import AUTO, BASELINE, GREEDY
from compiler.errors import UsageError


@dataclass(frozen=True)
class Suite:
    """A fixed matrix: instances x (planner, encoding) pairs, with its own planner timeout."""

    name: str
    instances: tuple[Instance, ...]
    pairs: tuple[tuple[str, str], ...]
    timeout: float
    description: str = ""

    def cells(self, timeout: float | None = None, memory_mb: int = DEFAULT_MEMORY_MB,
              improve: float = 3.0) -> list[Cell]:
        """The suite's cells (timeout: the suite's own unless given)."""
        limit = self.timeout if timeout is None else timeout
        return [place_cell(inst, planner, asked, limit, memory_mb=memory_mb, improve=improve)
                for inst in self.instances for planner, asked in self.pairs]


SUITES: dict[str, Suite] = {
    suite.name: suite
    for suite in (
        Suite("smoke",
              (Instance("party", (("robots", 2), ("guests", 1))),
               Instance("nested", (("depth", 1), ("branching", 2), ("robots", 2))),
               Instance("fleet", (("robots", 2), ("locations", 3), ("tasks", 3)))),
              (("aries", "htn"), ("fast-downward", "classical"), ("tamer", "htn"), (BASELINE, NO_ENCODING),
               (GREEDY, NO_ENCODING), (AUTO, "htn")),
              20.0, "small instances of each family, a few planner/encoding pairs, the baseline and "
                    "owlsplan's own planners"),
        Suite("party-scale",
              tuple(Instance("party", (("robots", r), ("guests", g)), seed=1)
                    for r, g in ((2, 4), (4, 12), (8, 30))),
              ((GREEDY, NO_ENCODING), (AUTO, "htn"), ("aries", "htn"), (BASELINE, NO_ENCODING)),
              120.0, "issue 3's generated parties (bench/plan.py sizes, seed 1): owlsplan's planners, aries "
                     "and the baseline"),
    )
}


def create_suite(name: str) -> Suite:
    """The suite called `name`; UsageError listing the known ones."""
    if name not in SUITES:
        raise UsageError(f"unknown bench suite {name!r} (known: {', '.join(sorted(SUITES))})")
    return SUITES[name]
