"""Give a unified-planning problem O(1) name checks while an encoding builds it.

UP checks every new action, fluent, object, task and method name against all
earlier ones by scanning lists, which is quadratic: 10 s of the 2,000-process
benchmark. `index_names` puts a set-backed `has_name` and recording `add_*`
methods on the problem *instance*, so its type stays UP's own (UP's gRPC
converter dispatches on the exact type) and clones are plain UP problems.
"""

from __future__ import annotations

import functools
from typing import Any

_ADDERS = ("add_action", "add_fluent", "add_object", "add_task", "add_method", "_add_user_type")


def index_names(problem: Any) -> Any:
    """Install the name index on `problem` and return it."""
    names: set[str] = set()

    def remember(item: Any) -> None:
        name = getattr(item, "name", None)
        if isinstance(name, str):
            names.add(name)

    def recording(method):
        @functools.wraps(method)
        def add(*args, **kwargs):
            result = method(*args, **kwargs)
            remember(result if result is not None else (args[0] if args else None))
            return result
        return add

    for adder in _ADDERS:
        if hasattr(problem, adder):
            setattr(problem, adder, recording(getattr(problem, adder)))
    problem.has_name = names.__contains__
    problem._has_name_method = names.__contains__  # what UP's mixins call
    if hasattr(problem, "_add_user_type_method"):
        problem._add_user_type_method = problem._add_user_type
    return problem
