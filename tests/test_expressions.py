"""Conditions and effects: SWRL as RDF, SWRL in XMLLiterals and PDDL strings mean the same."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from compiler import model as m
from compiler.errors import ModelError, UnsupportedError
from compiler.expressions import parse_sexpr
from compiler.load import load

EX = "http://example.org/e#"
OP = "http://owlsplan.org/vocab#"
HEADER = """\
@prefix process: <http://www.daml.org/services/owl-s/1.2/Process.owl#> .
@prefix expr: <http://www.daml.org/services/owl-s/1.2/generic/Expression.owl#> .
@prefix swrl: <http://www.w3.org/2003/11/swrl#> .
@prefix swrlb: <http://www.w3.org/2003/11/swrlb#> .
@prefix op: <http://owlsplan.org/vocab#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix : <http://example.org/e#> .
:Drink a owl:Class .
:holding a owl:ObjectProperty .
:weight a owl:DatatypeProperty .
:can1 a :Drink .
:AMIGO a op:Robot .
:P a process:AtomicProcess ; process:hasInput :r , :x , :n .
:r a process:Input ; process:parameterType op:Robot .
:x a process:Input ; process:parameterType :Drink .
:n a process:Input ; process:parameterType xsd:integer .
:Q a process:AtomicProcess .
"""

R, X, N = m.Var(EX + "r", OP + "Robot"), m.Var(EX + "x", EX + "Drink"), m.Var(EX + "n", m.XSD + "integer")
CAN = m.Const(EX + "can1")
FIVE = m.Const(5, m.XSD + "integer")

ATOMS = {
    "class": "[ a swrl:ClassAtom ; swrl:classPredicate :Drink ; swrl:argument1 :x ]",
    "prop": "[ a swrl:IndividualPropertyAtom ; swrl:propertyPredicate :holding ; "
            "swrl:argument1 :r ; swrl:argument2 :x ]",
    "data": "[ a swrl:DatavaluedPropertyAtom ; swrl:propertyPredicate :weight ; "
            "swrl:argument1 :x ; swrl:argument2 3 ]",
    "same": "[ a swrl:SameIndividualAtom ; swrl:argument1 :x ; swrl:argument2 :can1 ]",
    "different": "[ a swrl:DifferentIndividualsAtom ; swrl:argument1 :x ; swrl:argument2 :can1 ]",
    "less": "[ a swrl:BuiltinAtom ; swrl:builtin swrlb:lessThan ; swrl:arguments ( :n 5 ) ]",
    "geq": "[ a swrl:BuiltinAtom ; swrl:builtin swrlb:greaterThanOrEqual ; swrl:arguments ( :n 5 ) ]",
    "eq": "[ a swrl:BuiltinAtom ; swrl:builtin swrlb:equal ; swrl:arguments ( :n 5 ) ]",
}


def swrl(*atoms: str) -> str:
    items = " ".join(ATOMS[a] for a in atoms)
    return ("[ a expr:SWRL-Condition ; expr:expressionLanguage expr:SWRL ; "
            f"expr:expressionObject ( {items} ) ]")


def pddl(text: str, kind: str = "expr:Condition") -> str:
    return f'[ a {kind} ; expr:expressionLanguage expr:PDDL ; expr:expressionBody "{text}" ]'


def load_p(tmp_path: Path, extra: str) -> m.AtomicProcess:
    path = tmp_path / "e.ttl"
    path.write_text(HEADER + extra, encoding="utf-8")
    proc = load([path]).process(EX + "P")
    assert isinstance(proc, m.AtomicProcess)
    return proc


def precondition(tmp_path: Path, expression: str) -> m.Condition:
    return load_p(tmp_path, f":P process:hasPrecondition {expression} .").preconditions


def effects(tmp_path: Path, expression: str) -> tuple[m.Effect, ...]:
    extra = f":P process:hasResult [ a process:Result ; process:hasEffect {expression} ] ."
    return load_p(tmp_path, extra).results[0].effects


SAME_MEANING = [
    (("class",), "(Drink ?x)", m.Atom(EX + "Drink", (X,))),
    (("prop",), "(holding ?r ?x)", m.Atom(EX + "holding", (R, X))),
    (("data",), "(weight ?x 3)", m.Atom(EX + "weight", (X, m.Const(3, m.XSD + "integer")))),
    (("same",), "(= ?x can1)", m.Compare("=", X, CAN)),
    (("different",), "(not (= ?x can1))", m.Compare("!=", X, CAN)),
    (("less",), "(< ?n 5)", m.Compare("<", N, FIVE)),
    (("geq",), "(>= ?n 5)", m.Compare(">=", N, FIVE)),
    (("eq",), "(= ?n 5)", m.Compare("=", N, FIVE)),
    (("class", "prop"), "(and (Drink ?x) (holding ?r ?x))",
     m.And((m.Atom(EX + "Drink", (X,)), m.Atom(EX + "holding", (R, X))))),
    (("class", "less"), "(and (and (Drink ?x)) (< ?n 5))",
     m.And((m.Atom(EX + "Drink", (X,)), m.Compare("<", N, FIVE)))),
]


@pytest.mark.parametrize("atoms, text, expected", SAME_MEANING, ids=[t for _, t, _ in SAME_MEANING])
def test_swrl_and_pddl_give_equal_conditions(tmp_path: Path, atoms: tuple[str, ...], text: str,
                                             expected: m.Condition) -> None:
    assert precondition(tmp_path, swrl(*atoms)) == expected
    assert precondition(tmp_path, pddl(text)) == expected


SWRL_XML = """<swrl:AtomList xmlns:swrl="http://www.w3.org/2003/11/swrl#"
    xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
  <rdf:first><swrl:ClassAtom>
    <swrl:classPredicate rdf:resource="http://example.org/e#Drink"/>
    <swrl:argument1 rdf:resource="#x"/>
  </swrl:ClassAtom></rdf:first>
  <rdf:rest><swrl:AtomList>
    <rdf:first><swrl:IndividualPropertyAtom>
      <swrl:propertyPredicate rdf:resource="http://example.org/e#holding"/>
      <swrl:argument1 rdf:resource="http://example.org/e#r"/>
      <swrl:argument2 rdf:resource="http://example.org/e#x"/>
    </swrl:IndividualPropertyAtom></rdf:first>
    <rdf:rest rdf:resource="http://www.w3.org/1999/02/22-rdf-syntax-ns#nil"/>
  </swrl:AtomList></rdf:rest>
</swrl:AtomList>"""


def test_swrl_in_an_xml_literal_equals_swrl_rdf(tmp_path: Path) -> None:
    literal = (f'[ a expr:SWRL-Condition ; expr:expressionLanguage expr:SWRL ; '
               f'expr:expressionBody """{SWRL_XML}"""^^rdf:XMLLiteral ]')
    assert precondition(tmp_path, literal) == precondition(tmp_path, swrl("class", "prop"))


@pytest.mark.parametrize("text, expected", [
    ("(finished Q)", m.Atom(m.FINISHED, (m.Const(EX + "Q"),))),
    # finished(P, ...) arguments follow P's inputs in model order (unordered hasInput: by URI: n, r, x)
    ("(finished P ?n ?r ?x)", m.Atom(m.FINISHED, (m.Const(EX + "P"), N, R, X))),
    ("(or (Drink ?x) (Drink can1))", m.Or((m.Atom(EX + "Drink", (X,)), m.Atom(EX + "Drink", (CAN,))))),
    ("(DRINK ?X)", m.Atom(EX + "Drink", (X,))),
    ('(weight ?x \\"heavy\\")', m.Atom(EX + "weight", (X, m.Const("heavy", m.XSD + "string")))),
    ("(not (Robot ?r))", m.Not(m.Atom(OP + "Robot", (R,)))),
    ("(and)", m.TRUE),
    ("", m.TRUE),
])
def test_pddl_conditions(tmp_path: Path, text: str, expected: m.Condition) -> None:
    assert precondition(tmp_path, pddl(text, "expr:PDDL-Condition")) == expected


def test_pddl_comments_and_nesting() -> None:
    assert parse_sexpr("(and ; first\n (p ?x))", "w") == [["and", ["p", "?x"]]]


@pytest.mark.parametrize("text, error, fragment", [
    ("(flying ?x)", ModelError, "unknown predicate 'flying'"),
    ("(Drink ?x ?r)", ModelError, "takes 1 argument(s), given 2"),
    ("(Drink ?zz)", ModelError, "?zz is not a parameter of http://example.org/e#P"),
    ("(= ?x nobody)", ModelError, "unknown individual 'nobody'"),
    ("(and (Drink ?x)", ModelError, "unclosed"),
    ("(Drink ?x))", ModelError, "unmatched"),
    ("(Drink ?x) (Drink ?x)", ModelError, "several expressions"),
    ("(exists (?y) (Drink ?y))", UnsupportedError, "PDDL operator exists"),
    ("(finished Nowhere)", ModelError, "unknown process 'Nowhere'"),
])
def test_pddl_errors_name_the_expression(tmp_path: Path, text: str, error: type, fragment: str) -> None:
    with pytest.raises(error) as info:
        load_p(tmp_path, f":P process:hasPrecondition :pre . :pre expr:expressionLanguage expr:PDDL ; "
                         f'expr:expressionBody "{text}" .')
    assert str(info.value).startswith(EX + "pre: ") and fragment in str(info.value)


def test_ambiguous_names_outside_the_owner_namespace(tmp_path: Path) -> None:
    extra = ("<http://a.org/x#Cup> a owl:Class . <http://b.org/y#Cup> a owl:Class .\n"
             f":P process:hasPrecondition {pddl('(Cup ?x)')} .")
    with pytest.raises(ModelError, match="ambiguous: http://a.org/x#Cup, http://b.org/y#Cup"):
        load_p(tmp_path, extra)


def test_own_namespace_wins_over_foreign_names(tmp_path: Path) -> None:
    extra = f"<http://a.org/x#Drink> a owl:Class .\n:P process:hasPrecondition {pddl('(Drink ?x)')} ."
    assert load_p(tmp_path, extra).preconditions == m.Atom(EX + "Drink", (X,))


def test_several_preconditions_are_conjoined(tmp_path: Path) -> None:
    cond = precondition(tmp_path, f"{swrl('class')} , {pddl('(holding ?r ?x)')}")
    assert isinstance(cond, m.And) and set(cond.args) == {m.Atom(EX + "Drink", (X,)),
                                                          m.Atom(EX + "holding", (R, X))}


# ------------------------------------------------------------- effects ----
def test_pddl_effects_are_literals(tmp_path: Path) -> None:
    got = effects(tmp_path, pddl("(and (holding ?r ?x) (not (Drink ?x)))", "expr:PDDL-Expression"))
    assert got == (m.Effect(m.Atom(EX + "holding", (R, X))),
                   m.Effect(m.Atom(EX + "Drink", (X,)), positive=False))


def test_swrl_and_pddl_effects_agree(tmp_path: Path) -> None:
    swrl_effect = swrl("class", "prop").replace("SWRL-Condition", "SWRL-Expression")
    assert effects(tmp_path, swrl_effect) == effects(tmp_path, pddl("(and (Drink ?x) (holding ?r ?x))"))


@pytest.mark.parametrize("expression, fragment", [
    (swrl("class", "less"), "a comparison cannot be an effect"),
    (pddl("(or (Drink ?x) (Drink can1))"), "not a valid effect: (or (Drink ?x) (Drink can1))"),
    (pddl("(= ?x can1)"), "not a valid effect"),
])
def test_bad_effects(tmp_path: Path, expression: str, fragment: str) -> None:
    with pytest.raises(ModelError, match=re.escape(fragment)):
        effects(tmp_path, expression)


# --------------------------------------------------------- unsupported ----
@pytest.mark.parametrize("expression, error, fragment", [
    ('[ a expr:KIF-Condition ; expr:expressionBody "(x)" ]', UnsupportedError,
     "expression language KIF"),
    ('[ expr:expressionLanguage "DRS" ; expr:expressionBody "x" ]', UnsupportedError,
     "expression language DRS"),
    ('[ expr:expressionBody "(Drink ?x)" ]', UnsupportedError, "none given"),
    ("[ expr:expressionLanguage expr:SWRL ; expr:expressionObject ( [ a swrl:BuiltinAtom ; "
     "swrl:builtin swrlb:add ; swrl:arguments ( :n 1 ) ] ) ]", UnsupportedError, "SWRL builtin"),
    ("[ expr:expressionLanguage expr:SWRL ; expr:expressionObject ( [ a swrl:ClassAtom ; "
     "swrl:classPredicate :Drink ; swrl:argument1 :ghost ] ) ] . :ghost a swrl:Variable",
     ModelError, "variable <http://example.org/e#ghost> is not a parameter"),
    ("[ expr:expressionLanguage expr:SWRL ; expr:expressionObject ( [ a swrl:Atom ] ) ]",
     UnsupportedError, "SWRL atom of type"),
])
def test_unsupported_expressions(tmp_path: Path, expression: str, error: type, fragment: str) -> None:
    with pytest.raises(error) as info:
        precondition(tmp_path, expression)
    assert fragment in str(info.value) and EX + "P" in str(info.value)
