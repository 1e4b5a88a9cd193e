"""The work bound of the ways a goal program may run: every robot's load and walk, and their shares.

runtime.bounds walks the program once into ways (runtime.bound_options), each
a Counter of work keys; a Judge turns each way into the largest of its terms
(see runtime.bounds for what each counts) and takes the least over the ways.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from typing import Protocol

from compiler import model as m
from runtime.bound_classes import charge, class_ticks, producer_shares
from runtime.bound_fleet import SPREAD, VISIT, Legs, free_paths_ticks, spread_visits, visits_travel_ticks
from runtime.bound_options import Ways, Work
from runtime.bound_release import release_ticks
from runtime.bound_split import Flexible, Load, share, split
from runtime.bound_supply import Supply
from runtime.bound_tours import fleet_travel_ticks, tour_ticks, walk_floor_ticks
from runtime.bound_walks import ordered_walk_ticks

# Work keys: ("hw", class) ticks; ("loc", location) ticks; ("robot", robot) whole-robot ticks;
# ("part", robot, class) ticks over the robot's items of the class; ("visit", robot, places) 1;
# ("bodies",) whole-robot ticks of any robot; ("consume" | "produce", predicate) step counts;
# ("var" | "var part" | "var visit", variable, ...) as for a robot, for the robot filling a variable;
# ("able", variable, robots) 1: the robot filling it is one of them; ("node", who, places, path) 1: a
# visit; ("before", visit, visit) 1: an order of visits (runtime.bound_order). The last three: detail only.
Who = str | m.Var  # a robot URI, or a robot variable of one composite run
KINDS = {False: ("robot", "part", "visit"), True: ("var", "var part", "var visit")}
LOAD_KINDS = {"robot": 0, "var": 0, "part": 1, "var part": 1, "visit": 2, "var visit": 2, "node": 3}


class Walk(Protocol):
    """What the judge reads of the program walk (runtime.bounds)."""

    model: m.ProcessModel
    supplies: dict[str, Supply]
    arrival: dict[str, int]  # location -> earliest arrival of any capable robot
    able_at: dict[str, set[str]]  # location -> robots some step may drive there
    first: dict[tuple, int]  # load key -> earliest start of a step adding to it
    released: dict[frozenset[str], int]  # capable set -> earliest start of its steps
    cut: float  # earliest start of a recursive perform
    shared: dict[m.Var, set[str]]  # robot variable -> robots that may fill it
    steps: list[tuple[int, m.Term | None, list[str]]]  # earliest start, agent, capable robots
    classes: tuple[str, ...]  # item classes some step holds without its whole robot
    sets: list[frozenset[str]]  # robot sets judged by runtime.bound_classes


class Judge:
    """The work bound of each way the program may run (tours cached: ways share most places)."""

    def __init__(self, b: Walk):
        self.b, self.world = b, b.model.world
        self.tours: dict[tuple[str, frozenset, bool], int] = {}
        self.fleets: dict[tuple[frozenset[str], frozenset[str]], int] = {}
        self.drives: dict[tuple[frozenset, frozenset], int] = {}
        self.free: dict[tuple[frozenset, frozenset, frozenset], int] = {}
        self.legs_of_drives = Legs(self.world)
        self.before: set[tuple[tuple, tuple]] = set()  # the precedences of the way being judged
        self.indexed: tuple[Work, dict[Who, Load]] | None = None
        self.legs: dict[str, dict[tuple[str, str], int]] = {}
        self.heads: dict[str, list[tuple[int, m.Term | None]]] | None = None  # robot -> steps it can run

    def supplied(self, work: Work) -> Work:
        """Robot time of the producer steps every supply needs."""
        out: Work = Counter()
        for pred, sup in self.b.supplies.items():
            need = max(work["produce", pred], sup.producers(work["consume", pred])) * sup.ticks
            for cls in sup.classes:
                out["hw", cls] += need
            if sup.whole:
                out["bodies",] += need
            if sup.robot:
                out["robot", sup.robot] += need
            if sup.robots:
                shares = producer_shares(self.world, sup, self.b.classes, need)
                charge(out, self.b.sets, sup.robots, shares, None)
        return out

    def cheap(self, work: Work) -> int:
        """The bound of one way without travel (a lower bound of `full`)."""
        best = 0
        for key, ticks in work.items():
            if key[0] == "loc":
                best = max(best, self.b.arrival.get(key[1], 0) + ticks)
            elif key[0] == "hw":
                units = sum(1 for r in self.world.robots.values() for h in r.hardware if key[1] in h.types)
                best = max(best, math.ceil(ticks / units) if units else 0)
        everyone = [*self.world.robots, *self.b.shared]
        loads = self._index(work)
        return max([best, *(math.ceil(loads[who].busy()) for who in everyone if who in loads)])

    def full(self, work: Work, cutoff: float = math.inf) -> tuple[float, str]:
        """The bound of one way and its largest term: `cheap`, every robot's load with its travel,
        the robot variables' work split among robots, all bodies (a bound >= `cutoff` may be
        reported as `cutoff`: the least over ways is all that counts)."""
        terms, tours = {"cheap": self.cheap(work)}, {}
        for uri, robot in self.world.robots.items():
            terms[f"robot {_local(uri)}"], tours[uri] = self._busy(work, uri, [robot])
        for var, uris in self.b.shared.items():
            terms["variable"] = max(terms.get("variable", 0),
                                    self._busy(work, var, [self.world.robots[u] for u in uris])[0])
        own, flexible = self._loads(work)
        terms["share"] = share(own, flexible, tours)
        drives = self._drives(work) if self.world.robots else 0
        if self.world.robots:
            # the drives' tree holds every place driven to, each by any robot: never below the fleet's
            travel = max(sum(tours.values()), drives)
            terms["bodies"] = math.ceil((work["bodies",] + travel) / len(self.world.robots))
        everyone = frozenset(self.world.robots)  # other sets: their drives cost more than they gained
        terms["classes"] = class_ticks(work, lambda robots, places: (
            drives if robots == everyone else self._fleet_of(robots, places)))
        terms["release"] = release_ticks(work, self.b.released, self.b.cut, self._free_paths)
        # exact only between the other terms and the best way so far: all that can change the least
        terms["split"] = split(own, flexible, self._walk, max(terms.values()), cutoff, self._head)
        term = max(terms, key=lambda t: terms[t])
        return terms[term], term

    def _loads(self, work: Work) -> tuple[dict[str, Load], list[Flexible]]:
        """Every robot's own load, and each robot variable's load with the robots that may fill it."""
        loads = self._index(work)
        able = self._able(work)
        own = {uri: loads.get(uri, Load()) for uri in self.world.robots}
        flexible = [Flexible(loads[var], frozenset(uris) & able.get(var, frozenset(uris)), var)
                    for var, uris in self.b.shared.items() if var in loads]
        self.before = {(k[1], k[2]) for k in work if k[0] == "before"}
        return own, [f for f in flexible if f.robots and not f.load.empty]

    @staticmethod
    def _able(work: Work) -> dict[Who, frozenset[str]]:
        """The robots that may fill each robot variable of a way: able to run all its steps there."""
        able: dict[Who, frozenset[str]] = {}
        for key in work:
            if key[0] == "able":
                able[key[1]] = able.get(key[1], key[2]) & key[2]
        return able

    def _index(self, work: Work) -> dict[Who, Load]:
        """The load of every robot and robot variable in one way (cached for the way being judged)."""
        if self.indexed is not None and self.indexed[0] is work:
            return self.indexed[1]
        found: dict[Who, list] = {}  # whole, parts, groups, visits
        for key, value in work.items():
            kind = LOAD_KINDS.get(key[0])
            if kind is not None:
                load = found.setdefault(key[1], [0, {}, set(), set()])
                if kind == 0:
                    load[0] += value
                elif kind == 1:
                    load[1][key[2]] = load[1].get(key[2], 0) + value
                else:
                    load[kind].add(key[2] if kind == 2 else key[1:])
        loads = {who: Load(w, p, frozenset(g), frozenset(v)) for who, (w, p, g, v) in found.items()}
        self.indexed = (work, loads)
        return loads

    def _head(self, uri: str, fill: dict[m.Var, str]) -> int:
        """Earliest start of any step the robot may run when `fill` says who fills which variables.

        Robots move only in their own steps, so until then it stands at its start. Every step of the
        program counts (every branch, every way) unless its variable is filled by another robot.
        """
        if self.heads is None:
            self.heads = {}
            for start, agent, robots in sorted(self.b.steps, key=lambda x: x[0]):
                for robot in robots:
                    self.heads.setdefault(robot, []).append((start, agent))
        for start, agent in self.heads.get(uri, []):
            if not isinstance(agent, m.Var) or fill.get(agent, uri) == uri:
                return int(min(start, self.b.cut))
        return 0

    def _leg(self, uri: str) -> Callable[[str, str], int]:
        """A robot's travel ticks between two places (cached: the fillings ask the same legs)."""
        legs = self.legs.setdefault(uri, {})

        def leg(a: str, b: str) -> int:
            if (a, b) not in legs:
                legs[a, b] = self.world.travel_ticks(uri, a, b)
            return legs[a, b]
        return leg

    def _walk(self, uri: str, load: Load, exact: bool) -> int:
        """A robot's least walk from its start through a load's visits (in their order), or a quick floor."""
        robot = self.world.robots[uri]
        if not exact:
            key = (uri, load.groups, None)
            if key not in self.tours:
                self.tours[key] = walk_floor_ticks(self.world, robot, load.groups, self._leg(uri))
            return self.tours[key]
        before = frozenset(p for p in self.before if p[0] in load.visits and p[1] in load.visits)
        key = (uri, load.visits, before)
        if key not in self.tours:
            places, capacity = {v: v[1] for v in load.visits}, {v: v[3] for v in load.visits}
            walk = ordered_walk_ticks(self.world, robot, places, before, capacity)
            self.tours[key] = self._tour(robot, load.groups, False) if walk is None else walk
        return self.tours[key]

    def _busy(self, work: Work, who: Who, robots: list[m.Robot]) -> tuple[int, int]:
        """One robot's (or variable's) load and walk, from the start or from its first step; and the walk."""
        whole, part, _ = KINDS[isinstance(who, m.Var)]
        load = self._index(work).get(who, Load())
        groups = load.groups
        tour = min(self._tour(r, groups, False) for r in robots)
        total, parts = load.busy(), load.parts
        best = math.ceil(total + tour)
        first = min(self.b.first.get((whole, who), math.inf), self.b.cut)
        for cls, ticks in [(None, 0), *parts.items()]:  # the whole-robot steps and one class's steps
            start = min(first, self.b.first.get((part, who, cls), math.inf))
            if start < math.inf and work[whole, who] + ticks:
                free = min(self._tour(r, groups, True) for r in robots)
                best = max(best, math.ceil(start + work[whole, who] + ticks + free))
        return best, tour

    def _fleet_of(self, robots: frozenset[str], places: frozenset[str]) -> int:
        """`fleet_travel_ticks` of some robots, cached per robots and targets."""
        key = (robots, places)
        if key not in self.fleets:
            self.fleets[key] = fleet_travel_ticks(self.world, places, robots)
        return self.fleets[key]

    def _drives(self, work: Work) -> int:
        """`visits_travel_ticks` of a way's drives (cached per set of drives). A place every way drives
        to keeps its visit when ways merge, by any robot some step may drive there."""
        able = self._able(work)
        drives = {(k[1], k[2] & able.get(k[3], k[2])) for k in work if k[0] == VISIT}
        drives |= {(frozenset({k[1]}), frozenset(self.b.able_at.get(k[1], ())))
                   for k in work if k[0] == "loc"}
        pinned, spread = spread_visits(((k[1], k[3]), k[2], n) for k, n in work.items() if k[0] == SPREAD)
        key = (frozenset(drives | pinned), frozenset(spread.items()))
        if key not in self.drives:
            self.drives[key] = visits_travel_ticks(self.world, key[0], self.legs_of_drives, spread)
        return self.drives[key]

    def _free_paths(self, robots: frozenset[str], drives: frozenset, spread: frozenset) -> int:
        """`free_paths_ticks` of some robots through drives only they can make (cached)."""
        key = (robots, drives, spread)
        if key not in self.free:
            legs = self.legs_of_drives
            self.free[key] = free_paths_ticks(self.world, drives, len(robots), legs, dict(spread))
        return self.free[key]

    def _tour(self, robot: m.Robot, groups: frozenset, free: bool) -> int:
        """`tour_ticks`, cached per robot, set of groups and start."""
        key = (robot.uri, groups, free)
        if key not in self.tours:
            self.tours[key] = tour_ticks(self.world, robot, groups, free)
        return self.tours[key]

    def least(self, ways: Ways) -> tuple[int, str]:
        """The least bound over the ways and its winning term (cheapest first; stop when no way can
        beat the best)."""
        works = sorted(((self.cheap(w + self.supplied(w)), w + self.supplied(w)) for w in ways),
                       key=lambda x: x[0])
        best, term = math.inf, ""
        for cheap, work in works:
            if cheap >= best:
                break
            value, how = self.full(work, best)
            if value < best:
                best, term = value, how
        return (0, "") if best == math.inf else (int(best), term)


def _local(uri: str) -> str:
    """The local name of a URI (for the name of a bound's term)."""
    return uri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
