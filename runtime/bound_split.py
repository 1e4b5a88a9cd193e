"""Work that several robots could do, split among them: the busiest robot's least load.

A robot variable of one composite run (TakeOrder_robot of one guest, the
robot of one FindEmptyDrink loop) is filled by one robot, which then runs
every step naming it. So for each way the program runs, the makespan is at
least, over all ways of filling the variables with capable robots, the least
of the latest robot end: the earliest start of a step it may run (robots
move only in their own steps), its own steps, the steps of the variables it
fills, and its shortest walk from its start through all their places. Two
terms:

- `split`: that minimum exactly, when the fillings are few (MAX_LEAVES):
  every filling is timed with a cheap walk bound (a spanning tree, below the
  shortest walk) first, then the most promising ones with the shortest walk
  through the visits in their order (runtime.bound_walks) until no cheap
  value can beat the best of those;
- `share`: for any size, per set S of robots, the work of the variables only
  robots of S can fill, poured into S's robots above each one's own load and
  walk (water filling): no robot can run less than its own work, and together
  they run all of it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from fractions import Fraction

Groups = frozenset[frozenset[str]]
Walk = Callable[[str, "Load", bool], int]  # robot URI, load, exact -> least travel (ticks) through its visits
Head = Callable[[str, dict], int]  # robot URI, {variable: robot filling it} -> earliest start of a step
MAX_LEAVES = 256  # fillings timed one by one: 2 robots x 8 variables


@dataclass(frozen=True)
class Load:
    """Time a robot is surely busy with some steps: whole-robot ticks, ticks per item class, places."""

    whole: Fraction | int = 0
    parts: dict[str, Fraction] = field(default_factory=dict)
    groups: Groups = frozenset()
    visits: frozenset[tuple] = frozenset()  # the drives (runtime.bound_order), for walks in order

    def plus(self, other: Load) -> Load:
        """The steps of both, on one robot."""
        parts = dict(self.parts)
        for cls, ticks in other.parts.items():
            parts[cls] = parts.get(cls, 0) + ticks
        return Load(self.whole + other.whole, parts, self.groups | other.groups, self.visits | other.visits)

    def busy(self) -> Fraction:
        """Busy time without travel: the whole-robot ticks and the largest class's part (parts of
        different classes may overlap)."""
        return self.whole + max(self.parts.values(), default=0)

    def ticks(self, cls: str | None) -> Fraction:
        """The whole-robot ticks and one class's part (None: no part)."""
        return self.whole + (self.parts.get(cls, 0) if cls else 0)

    @property
    def empty(self) -> bool:
        return not self.whole and not any(self.parts.values()) and not self.groups


@dataclass(frozen=True)
class Flexible:
    """A robot variable's steps and the robots that may fill it."""

    load: Load
    robots: frozenset[str]
    who: Hashable = None  # the variable


def no_head(robot: str, fill: dict) -> int:
    """No step of the robot is known to wait: it may start at once."""
    return 0


def split(own: dict[str, Load], flexible: list[Flexible], walk: Walk, floor: int = 0,
          cutoff: float = math.inf, head: Head = no_head) -> float:
    """Least over fillings of the busiest robot's first start, load and walk, for a way whose other
    terms give `floor`: exact between `floor` and `cutoff` (a value <= floor means "no more than
    floor", one >= cutoff "at least cutoff"); 0 when there are too many fillings."""
    free = [f for f in flexible if len(f.robots) > 1]
    fixed = [f for f in flexible if len(f.robots) == 1]
    own = _settled(own, fixed)
    if math.prod(len(f.robots) for f in free) > MAX_LEAVES:
        return 0
    leaves = []
    for choice in itertools.product(*(sorted(f.robots) for f in free)):
        loads = dict(own)
        for f, robot in zip(free, choice, strict=True):
            loads[robot] = loads.get(robot, Load()).plus(f.load)
        fill = {f.who: robot for f, robot in zip(free, choice, strict=True)}
        fill.update((f.who, min(f.robots)) for f in fixed)
        starts = {robot: head(robot, fill) for robot, load in loads.items() if not load.empty}
        leaves.append((_busiest(loads, starts, walk, False, math.inf), loads, starts))
    leaves.sort(key=lambda x: x[0])
    best = cutoff
    for cheap, loads, starts in leaves:  # exact >= cheap for every leaf, so the rest cannot beat `best`
        if cheap >= best or best <= floor:
            break
        best = min(best, max(cheap, _busiest(loads, starts, walk, True, best)))
    return best


def _settled(own: dict[str, Load], fixed: Iterable[Flexible]) -> dict[str, Load]:
    """Own loads with the variables only one robot can fill added to that robot."""
    out = dict(own)
    for f in fixed:
        (robot,) = f.robots
        out[robot] = out.get(robot, Load()).plus(f.load)
    return out


def _busiest(loads: dict[str, Load], starts: dict[str, int], walk: Walk, exact: bool, enough: float) -> int:
    """The largest robot end of one filling (first start, load, least walk), or a value >= `enough`."""
    busiest = 0
    for robot, load in sorted(loads.items(), key=lambda x: -x[1].busy()):  # the likely busiest first
        busiest = max(busiest, math.ceil(starts.get(robot, 0) + load.busy() + walk(robot, load, exact)))
        if busiest >= enough:
            break
    return busiest


def share(own: dict[str, Load], flexible: list[Flexible], tours: dict[str, int]) -> int:
    """Water filling per set of robots that must fill some variables, per item class (or whole robots)."""
    best = 0
    classes = {None, *(c for f in flexible for c in f.load.parts)}
    for robots in {f.robots for f in flexible}:
        inside = [f for f in flexible if f.robots <= robots]
        for cls in classes:
            floors = [own.get(r, Load()).ticks(cls) + tours.get(r, 0) for r in robots]
            best = max(best, fill_level(floors, sum(f.load.ticks(cls) for f in inside)))
    return best


def fill_level(floors: list[Fraction | int], amount: Fraction | int) -> int:
    """Least level L with sum(max(0, L - floor)) >= amount: the busiest robot when work pours freely."""
    if not floors or amount <= 0:
        return 0
    level, poured, below = Fraction(min(floors)), Fraction(0), 0
    for i, floor in enumerate(sorted(floors)):
        step = (floor - level) * below
        if poured + step >= amount:
            return math.ceil(level + (amount - poured) / below)
        poured, level, below = poured + step, Fraction(floor), i + 1
    return math.ceil(level + (amount - poured) / below)
