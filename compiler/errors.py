"""One exception tree; every message names the element and where it came from.

`cli.py` catches `OwlsError`, prints `str(err)` as one line and exits 2.
`NoPlan` is not an error of the input: the CLI maps it to exit code 1.
"""

from __future__ import annotations


class OwlsError(Exception):
    """Base of every error owlsplan reports to a user."""

    exit_code = 2


class InputError(OwlsError):
    """A file could not be read or parsed."""

    def __init__(self, source: str, what: str, line: int | None = None, hint: str = ""):
        super().__init__(_line(f"{source}:{line}" if line is not None else source, what, hint))
        self.source, self.line = source, line


def _line(where: str, what: str, hint: str) -> str:
    """`where: what (hint)`: the one line a user reads."""
    return f"{where}: {what}" + (f" ({hint})" if hint else "")


class ModelError(OwlsError):
    """The OWL-S model is readable but wrong: dangling reference, cycle, ..."""

    def __init__(self, uri: str, what: str, hint: str = ""):
        super().__init__(_line(uri, what, hint))
        self.uri = uri


class UnsupportedError(ModelError):
    """A construct, expression language or version owlsplan does not handle."""

    def __init__(self, uri: str, what: str, hint: str = ""):
        super().__init__(uri, f"unsupported {what}", hint)


class UsageError(OwlsError):
    """Bad command-line usage: unknown encoding, ambiguous goal, ..."""


class TooLarge(OwlsError):
    """The input is valid but grounding it would exhaust memory: refused before planning."""


class NoPlan(OwlsError):
    """Valid input, but no plan exists (or none was found in time)."""

    exit_code = 1

    PROVEN, TIMEOUT, FAILED = "no-plan", "timeout", "crash"  # what `status` says: why there is no plan

    def __init__(self, reason: str, status: str = PROVEN):
        super().__init__(f"no plan: {reason}")
        self.reason = reason
        self.status = status  # PROVEN (checks or a planner showed none exists), TIMEOUT, FAILED
