"""Two-way name table: generated planning identifiers <-> OWL-S URIs.

Every identifier an encoding puts into a unified-planning problem (type,
object, fluent, action, task, method) is registered here with its kind and
the URI (or a short description) it stands for, so that plans and exported
PDDL/HDDL can be read in OWL-S terms.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from compiler.errors import ModelError

if TYPE_CHECKING:
    from unified_planning.io import PDDLWriter

KINDS = ("type", "object", "fluent", "action", "task", "method")


@dataclass(frozen=True)
class NameEntry:
    kind: str
    uri: str  # OWL-S URI, or a description for generated bookkeeping items


def sanitize(text: str) -> str:
    """Turn a URI tail or label into a PDDL-safe identifier (letters, digits, _)."""
    tail = text.rsplit("#", 1)[-1]
    ident = re.sub(r"[^A-Za-z0-9_]+", "_", tail).strip("_") or "x"
    return ident if ident[0].isalpha() else "n_" + ident


class NameTable:
    """Map generated identifiers to (kind, URI) and back."""

    def __init__(self) -> None:
        self._entries: dict[str, NameEntry] = {}
        self._by_key: dict[tuple[str, str], str] = {}

    def add(self, name: str, kind: str, uri: str) -> str:
        """Register `name`; the same name twice for different things is a bug in an encoding."""
        entry = NameEntry(kind, uri)
        old = self._entries.get(name)
        if old is not None and old != entry:
            raise ModelError(uri, f"name {name!r} already used for {old.kind} {old.uri}",
                             "rename one of them")
        self._entries[name] = entry
        self._by_key.setdefault((kind, uri), name)
        return name

    def fresh(self, base: str, kind: str, uri: str) -> str:
        """Register and return a new unique identifier derived from `base`."""
        stem = sanitize(base)
        name, n = stem, 1
        while name in self._entries:
            n += 1
            name = f"{stem}_{n}"
        return self.add(name, kind, uri)

    def name_for(self, kind: str, uri: str) -> str | None:
        """The first identifier registered for (kind, uri), if any."""
        return self._by_key.get((kind, uri))

    def uri_of(self, name: str) -> str:
        return self._entries[name].uri

    def kind_of(self, name: str) -> str:
        return self._entries[name].kind

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def items(self) -> list[tuple[str, NameEntry]]:
        return list(self._entries.items())

    def to_json(self, writer: PDDLWriter | None = None) -> dict[str, Any]:
        """Return {identifier: {kind, uri, up_name}}; with a writer, keyed by its mangled names.

        Call after the writer wrote domain and problem (it names items while writing).
        """
        out: dict[str, Any] = {}
        for name, entry in sorted(self._entries.items()):
            key = name if writer is None else _mangled(writer, entry.kind, name)
            if key is not None:
                out[key] = {"kind": entry.kind, "uri": entry.uri, "up_name": name}
        return out


def _mangled(writer: PDDLWriter, kind: str, name: str) -> str | None:
    """The writer's PDDL name for the UP item `name` of `kind`; None if it was not written."""
    from unified_planning.exceptions import UPException

    try:
        return writer.get_pddl_name(_LOOKUP[kind](writer.problem, name))
    except (StopIteration, UPException, KeyError, ValueError):
        return None  # e.g. a kind type no parameter uses: the writer leaves it out


def _user_type(problem: Any, name: str) -> Any:
    return next(t for t in problem.user_types if t.name == name)


def _method(problem: Any, name: str) -> Any:
    return next(m for m in problem.methods if m.name == name)


def _task(problem: Any, name: str) -> Any:
    return next(t for t in problem.tasks if t.name == name)


_LOOKUP = {
    "type": _user_type,
    "object": lambda p, n: p.object(n),
    "fluent": lambda p, n: p.fluent(n),
    "action": lambda p, n: p.action(n),
    "task": _task,
    "method": _method,
}
