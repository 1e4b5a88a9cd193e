"""Named benchmark suites (`owlsplan bench --suite NAME`): fixed matrices anyone can rerun.

A suite lists instances and planner/encoding pairs rather than a full grid,
so it stays small; its cells are built by batch.matrix like any grid's, with
unsupported pairs kept as n/a.
"""

from __future__ import annotations

from dataclasses import dataclass

from batch.matrix import BASELINE, DEFAULT_MEMORY_MB, NO_ENCODING, Cell, Instance, planner_entry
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
        cells = []
        for inst in self.instances:
            for planner, encoding in self.pairs:
                spec = planner_entry(planner) if planner != BASELINE else {}
                applicable = planner == BASELINE or encoding in spec["encodings"]
                cells.append(Cell(inst, planner, encoding, limit, memory_mb,
                                  applicable=applicable, spec=spec, improve=improve))
        return cells


SUITES: dict[str, Suite] = {
    suite.name: suite
    for suite in (
        Suite("smoke",
              (Instance("party", (("robots", 2), ("guests", 1))),
               Instance("nested", (("depth", 1), ("branching", 2), ("robots", 2))),
               Instance("fleet", (("robots", 2), ("locations", 3), ("tasks", 3)))),
              (("aries", "htn"), ("fast-downward", "classical"), ("tamer", "htn"), (BASELINE, NO_ENCODING)),
              20.0, "small instances of each family, a few planner/encoding pairs and the baseline"),
    )
}


def create_suite(name: str) -> Suite:
    """The suite called `name`; UsageError listing the known ones."""
    if name not in SUITES:
        raise UsageError(f"unknown bench suite {name!r} (known: {', '.join(sorted(SUITES))})")
    return SUITES[name]
