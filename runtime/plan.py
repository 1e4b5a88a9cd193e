"""Plans in model terms: which process, with which arguments, by whom, when."""

from __future__ import annotations

from dataclasses import dataclass, field

from compiler.model import Const


@dataclass(frozen=True)
class PlanStep:
    """One execution of an atomic process, times in integer ticks."""

    start: int
    duration: int
    process: str  # atomic process URI
    args: tuple[tuple[str, Const], ...]  # parameter URI -> value (inputs and outputs)
    robot: str | None = None  # robot URI, None for agent-less web services
    path: tuple[str, ...] = ()  # construct URIs from the goal down to the Perform, when known

    def __post_init__(self) -> None:
        if self.start < 0 or self.duration < 0:
            raise ValueError(f"step {self.process} has negative time {self.start}+{self.duration}")

    @property
    def end(self) -> int:
        return self.start + self.duration

    def arg(self, param_uri: str) -> Const:
        for uri, value in self.args:
            if uri == param_uri:
                return value
        raise KeyError(param_uri)


@dataclass
class Plan:
    """A timed plan; steps sorted by start time."""

    steps: list[PlanStep] = field(default_factory=list)
    tick: float = 0.1
    encoding: str = ""
    planner: str = ""

    def __post_init__(self) -> None:
        self.steps.sort(key=lambda s: (s.start, s.end, s.process))

    @property
    def makespan(self) -> int:
        return max((s.end for s in self.steps), default=0)

    @property
    def robots(self) -> set[str]:
        return {s.robot for s in self.steps if s.robot is not None}

    @property
    def busy_time(self) -> int:
        return sum(s.duration for s in self.steps)
