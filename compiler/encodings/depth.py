"""The least decomposition depth of an HTN problem, counted the way aries counts it.

aries solves a hierarchical problem at depth d = 0, 1, 2, ... and proves
each shallower depth plan-free before it finds a plan. At depth d it refines
the initial task network d times: a primitive subtask needs one level (its
action), a method with subtasks needs one level plus the deepest of its
subtasks, a method without subtasks one level. So no complete decomposition
of the goal fits in fewer levels than the shortest derivation in the
task/method graph, preconditions ignored; starting aries there loses no plan.
"""

from __future__ import annotations

import math
from typing import Any

from unified_planning.model.htn import Task

Heights = dict[str, float]


def min_depth(problem: Any) -> int:
    """The least depth any complete decomposition of `problem`'s task network can have."""
    heights = task_heights(problem)
    subtasks = problem.task_network.subtasks
    need = max((_height_of(s.task, heights) for s in subtasks), default=0)
    # an unreachable task: no plan at any depth; aries says so itself, so start at 0
    return int(need) if math.isfinite(need) else 0


def task_heights(problem: Any) -> Heights:
    """Least decomposition height of every abstract task (inf: no finite decomposition).

    A fixpoint over the method graph (recursive loop tasks reach theirs
    through an exit method); each round lowers at least one task or stops.
    """
    heights: Heights = {t.name: math.inf for t in problem.tasks}
    changed = True
    while changed:
        changed = False
        for method in problem.methods:
            h = _method_height(method, heights)
            name = method.achieved_task.task.name
            if h < heights[name]:
                heights[name], changed = h, True
    return heights


def _method_height(method: Any, heights: Heights) -> float:
    """One level for the method plus its deepest subtask."""
    return 1 + max((_height_of(s.task, heights) for s in method.subtasks), default=0)


def _height_of(target: Any, heights: Heights) -> float:
    """An action takes one level (aries refines it into its chronicle); a task its height."""
    return heights.get(target.name, math.inf) if isinstance(target, Task) else 1
