"""The three encodings of a process model into unified-planning problems.

`create_encoding(name)` is the only way the rest of owlsplan picks one.
"""

from __future__ import annotations

from compiler.encodings import upsetup
from compiler.encodings.base import ActionInfo, CompiledProblem, Encoding
from compiler.encodings.classical import ClassicalEncoding
from compiler.encodings.flat import FlatEncoding
from compiler.encodings.htn import HtnEncoding
from compiler.errors import UsageError

upsetup.install()  # before the first problem creates UP's environment

ENCODINGS: dict[str, type[Encoding]] = {
    "htn": HtnEncoding,
    "flat": FlatEncoding,
    "classical": ClassicalEncoding,
}


def create_encoding(name: str) -> Encoding:
    """The encoding registered as `name`."""
    if name not in ENCODINGS:
        raise UsageError(f"unknown encoding {name!r}: choose one of {', '.join(ENCODINGS)}")
    return ENCODINGS[name]()


__all__ = ["ENCODINGS", "ActionInfo", "CompiledProblem", "Encoding", "create_encoding"]
