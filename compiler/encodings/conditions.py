"""Conditions of the model -> unified-planning expressions, and their DNF cases."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import unified_planning.shortcuts as ups

from compiler import model as m
from compiler.encodings.common import Builder
from compiler.errors import ModelError, UnsupportedError

Scope = Mapping[str, Any]  # Var id -> UP parameter or expression


def term_expr(b: Builder, term: m.Term, scope: Scope) -> Any:
    """The UP expression of a term: a scoped parameter or an object."""
    if isinstance(term, m.Const):
        return b.obj(term)
    if term.id not in scope:
        raise ModelError(term.id, "variable is used where it is not bound",
                         "bind it through a parameter or Perform of the enclosing process")
    return scope[term.id]


def atom_expr(b: Builder, atom: m.Atom, scope: Scope) -> Any:
    """The fluent expression of an atom (class, property or FINISHED)."""
    if atom.predicate == m.FINISHED:
        return _finished_expr(b, atom, scope)
    args = tuple(term_expr(b, a, scope) for a in atom.args)
    kinds = tuple(b.kind_of_term(a) for a in atom.args)
    if len(args) == 1:
        fl = b.class_fluent(atom.predicate)
        return fl(*args) if b.fluent_kinds[fl.name] == kinds else ups.FALSE()
    if len(args) == 2:
        return b.property_fluent(atom.predicate, kinds)(*args)
    raise UnsupportedError(atom.predicate, f"atom with {len(args)} arguments",
                           "use class (1) or property (2) atoms")


def _finished_expr(b: Builder, atom: m.Atom, scope: Scope) -> Any:
    proc_uri = str(atom.args[0].value) if isinstance(atom.args[0], m.Const) else ""
    proc = b.model.processes.get(proc_uri)
    if not isinstance(proc, m.AtomicProcess):
        raise UnsupportedError(proc_uri or str(atom.args[0]), "finished() of a non-atomic process",
                               "test finished() of an atomic process")
    if len(atom.args) == 1:
        return b.finished_any_fluent(proc_uri)()
    if len(atom.args) != len(proc.inputs) + 1:
        raise ModelError(proc_uri, f"finished() has {len(atom.args) - 1} arguments, "
                         f"the process has {len(proc.inputs)} inputs", "give all inputs or none")
    return b.finished_fluent(proc)(*(term_expr(b, a, scope) for a in atom.args[1:]))


def condition_expr(b: Builder, cond: m.Condition, scope: Scope) -> Any:
    """The UP expression of any condition."""
    if isinstance(cond, m.Atom):
        return atom_expr(b, cond, scope)
    if isinstance(cond, m.Compare):
        return _compare_expr(b, cond, scope)
    if isinstance(cond, m.Not):
        return ups.Not(condition_expr(b, cond.arg, scope))
    parts = [condition_expr(b, c, scope) for c in cond.args]
    if isinstance(cond, m.And):
        return ups.And(*parts) if parts else ups.TRUE()
    return ups.Or(*parts) if parts else ups.FALSE()


def _compare_expr(b: Builder, cond: m.Compare, scope: Scope) -> Any:
    left, right = term_expr(b, cond.left, scope), term_expr(b, cond.right, scope)
    kinds = {b.kind_of_term(cond.left), b.kind_of_term(cond.right)}
    if cond.op in ("=", "!="):
        same = ups.Equals(left, right) if len(kinds) == 1 else ups.FALSE()
        return same if cond.op == "=" else ups.Not(same)
    if kinds != {"value"}:
        raise UnsupportedError(str(cond.left), f"comparison {cond.op} between objects",
                               "compare data values only")
    return b.compare_fluent(cond.op)(left, right)


def literals(cond: m.Condition) -> list[m.Condition]:
    """Flatten a conjunction into its conjuncts (a non-And is one conjunct)."""
    if isinstance(cond, m.And):
        return [x for c in cond.args for x in literals(c)]
    return [cond]


def dnf(cond: m.Condition) -> list[list[m.Condition]]:
    """Disjunctive normal form: a list of cases, each a list of literals.

    `dnf(Not(c1 and c2))` gives one case per negated conjunct, so every
    branch/loop test becomes methods or actions with conjunctive preconditions.
    """
    if isinstance(cond, m.Not):
        return _dnf_not(cond.arg)
    if isinstance(cond, m.And):
        cases: list[list[m.Condition]] = [[]]
        for c in cond.args:
            cases = [a + x for a, x in itertools.product(cases, dnf(c))]
        return cases
    if isinstance(cond, m.Or):
        return [case for c in cond.args for case in dnf(c)]
    return [[cond]]


def _dnf_not(cond: m.Condition) -> list[list[m.Condition]]:
    if isinstance(cond, m.Not):
        return dnf(cond.arg)
    if isinstance(cond, m.And):
        return dnf(m.Or(tuple(m.Not(c) for c in cond.args)))
    if isinstance(cond, m.Or):
        return dnf(m.And(tuple(m.Not(c) for c in cond.args)))
    return [[m.Not(cond)]]


def condition_vars(cond: m.Condition) -> list[m.Var]:
    """Variables of a condition, in order of appearance (FINISHED's process Const skipped)."""
    if isinstance(cond, m.Atom):
        return [a for a in cond.args if isinstance(a, m.Var)]
    if isinstance(cond, m.Compare):
        return [a for a in (cond.left, cond.right) if isinstance(a, m.Var)]
    if isinstance(cond, m.Not):
        return condition_vars(cond.arg)
    return [v for c in cond.args for v in condition_vars(c)]


def uses_finished_any(cond: m.Condition) -> set[str]:
    """Process URIs tested as finished() with only the process argument."""
    if isinstance(cond, m.Atom):
        hit = cond.predicate == m.FINISHED and len(cond.args) == 1
        return {str(cond.args[0].value)} if hit else set()  # type: ignore[union-attr]
    if isinstance(cond, m.Compare):
        return set()
    if isinstance(cond, m.Not):
        return uses_finished_any(cond.arg)
    return set().union(*(uses_finished_any(c) for c in cond.args))
