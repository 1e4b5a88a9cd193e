"""How much work waits behind each Perform in the goal program: list scheduling's critical-path priority.

A step's tail is the least fixed time (plus a guessed drive per trip,
runtime.greedy_static.mean_travel) of what must follow it in sequence: the
later parts of every Sequence around it, in its own body and, through the
Performs of that body's composite, in the bodies above. Parallel parts count
their longest branch, a Choice or If-Then-Else its cheapest one, a loop its
body once. A TakeOrder's AskOrder has the guest's whole ServeDrink behind it;
a CleanupDrink's Dispose has nothing: the rules (runtime.greedy_rank_blend)
take long tails first, as list scheduling by critical path does.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from compiler import model as m
from runtime.greedy_static import mean_travel
from runtime.memo import per_model


def _least(parts: list[int]) -> int:
    return min(parts, default=0)


def _longest(parts: list[int]) -> int:
    return max(parts, default=0)


# how a construct's length follows from its parts' (a loop's body counts once); If-Then-Else: _least
COMBINE: dict[type, Callable[[list[int]], int]] = {
    m.Sequence: sum, m.AnyOrder: sum, m.SplitJoin: _longest, m.Split: _longest, m.Choice: _least,
    m.IfThenElse: _least, m.RepeatWhile: sum, m.RepeatUntil: sum,
}


@dataclass
class _Tails:
    """The walk over every composite body: lengths of constructs, ticks after each Perform."""

    model: m.ProcessModel
    drive: int
    lengths: dict[str, int] = field(default_factory=dict)  # composite URI -> ticks of its body
    local: dict[str, int] = field(default_factory=dict)  # Perform URI -> ticks after it in its body
    home: dict[str, str] = field(default_factory=dict)  # Perform URI -> URI of the composite holding it
    users: dict[str, list[str]] = field(default_factory=dict)  # composite URI -> Performs of it
    outer: dict[str, int] = field(default_factory=dict)  # composite URI -> ticks after any run of it

    def length(self, c: m.Construct | None) -> int:
        """The least fixed ticks the construct takes (the critical path through it)."""
        if c is None:
            return 0
        if isinstance(c, m.Perform):
            return self.perform_length(c)
        parts = [self.length(x) for x in m.children(c)]
        if isinstance(c, m.IfThenElse) and None in (c.then, c.orelse):
            parts.append(0)  # the condition may skip the only branch
        return COMBINE.get(type(c), sum)(parts)

    def perform_length(self, p: m.Perform) -> int:
        proc = self.model.processes.get(p.process)
        if isinstance(proc, m.AtomicProcess):
            return proc.duration.ticks + (self.drive if proc.duration.travel_to else 0)
        if not isinstance(proc, m.CompositeProcess) or proc.uri in self.lengths:
            return self.lengths.get(p.process, 0)
        self.lengths[proc.uri] = 0  # a recursive process counts nothing for its own run
        self.lengths[proc.uri] = self.length(proc.body)
        return self.lengths[proc.uri]

    def visit(self, c: m.Construct, after: int, home: str) -> None:
        """Record, for every Perform under `c`, the ticks after it inside the body (`after` follows c)."""
        if isinstance(c, m.Perform):
            self.local[c.uri], self.home[c.uri] = after, home
            self.users.setdefault(c.process, []).append(c.uri)
            return
        kids = m.children(c)
        if isinstance(c, m.Sequence):
            rests = [sum(self.length(k) for k in kids[i + 1:]) for i in range(len(kids))]
            for k, rest in zip(kids, rests, strict=True):
                self.visit(k, after + rest, home)
        else:
            for k in kids:
                self.visit(k, after, home)

    def after(self, composite: str, seen: frozenset[str] = frozenset()) -> int:
        """The least ticks after any run of the composite (0 for the goal or a recursive one)."""
        if composite not in self.outer:
            users = self.users.get(composite, [])
            if composite in seen or not users:
                return 0
            self.outer[composite] = min(self.local[u] + self.after(self.home[u], seen | {composite})
                                        for u in users)
        return self.outer[composite]


def _bodies(model: m.ProcessModel) -> Iterator[m.CompositeProcess]:
    return (p for p in model.composite if p.body is not None)


def tails(model: m.ProcessModel) -> dict[str, int]:
    """Per Perform URI: the ticks of what must follow it in sequence, up to the goal."""
    t = _Tails(model, mean_travel(model))
    for proc in _bodies(model):
        t.visit(proc.body, 0, proc.uri)  # type: ignore[arg-type]
    return {uri: local + t.after(t.home[uri]) for uri, local in t.local.items()}


tails_of = per_model(tails)  # the rules ask at every step
