"""Read plans that external planners wrote for our exported PDDL/HDDL.

Accepted: unified-planning's plan formats — `(action args)` per line
(sequential) or `t: (action args) [d]` (time-triggered) — and the IPC HTN
format (`==>`, numbered primitive lines, `root ...`, `<==`), whose
primitive actions are read as a sequence. Lines starting with `;` are comments.
"""

from __future__ import annotations

import re
from pathlib import Path

from compiler.errors import InputError
from runtime.plan import Plan

IPC_PRIMITIVE = re.compile(r"^\s*\d+\s+([^\s()]+)((?:\s+[^\s()]+)*)\s*$")


def _ipc_to_sequential(lines: list[str]) -> list[str]:
    """Primitive actions of an IPC HTN plan, as `(action args)` lines."""
    out = []
    for line in lines:
        if line.startswith(("==>", "<==", "root")) or "->" in line:
            continue
        match = IPC_PRIMITIVE.match(line)
        if match:
            out.append(f"({match.group(1)}{match.group(2)})")
    return out


def _plan_lines(text: str) -> list[str]:
    lines = [ln.strip() for ln in text.splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith(";")]
    if lines and lines[0].startswith("==>"):
        return _ipc_to_sequential(lines)
    return lines


def read_plan_file(path: Path, compiled) -> Plan:
    """Parse a plan file against the compiled problem and map it to model terms."""
    from unified_planning.io import PDDLReader, PDDLWriter

    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(str(path), f"cannot read plan: {err}") from err
    lines = _plan_lines(text)
    if not lines:
        raise InputError(str(path), "plan file has no actions")
    writer = PDDLWriter(compiled.problem)
    writer.get_domain()  # fixes the mangled names the plan refers to
    writer.get_problem()  # ... including those of the objects
    try:
        up_plan = PDDLReader().parse_plan_string(compiled.problem, "\n".join(lines), writer.get_item_named)
    except Exception as err:  # noqa: BLE001 - UP raises many kinds on bad plans
        raise InputError(str(path), f"not a plan for this problem: {err}",
                         hint="export the problem with `owlsplan compile --out` and plan for that") from err
    return compiled.decode(up_plan)
