"""The loader: safe file reading, OWL-S 1.1/1.2 processes, Performs and control constructs."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from compiler import model as m
from compiler.errors import InputError, ModelError, OwlsError, UnsupportedError, UsageError
from compiler.load import load
from compiler.rdf import read_graph

DATA = Path(__file__).parent / "data" / "owls"
EX = "http://example.org/t#"
OP = "http://owlsplan.org/vocab#"
P12 = "http://www.daml.org/services/owl-s/1.2/Process.owl#"

HEADER = """\
@prefix process: <http://www.daml.org/services/owl-s/1.2/Process.owl#> .
@prefix expr: <http://www.daml.org/services/owl-s/1.2/generic/Expression.owl#> .
@prefix list: <http://www.daml.org/services/owl-s/1.2/generic/ObjectList.owl#> .
@prefix op: <http://owlsplan.org/vocab#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix : <http://example.org/t#> .
:AMIGO a op:Robot ; op:at :start .
:start a op:Location ; op:x 0 ; op:y 0 .
"""
ACTIONS = "".join(f""":A{i} a process:AtomicProcess ; process:hasInput :A{i}_robot .
:A{i}_robot a process:Input ; process:parameterType op:Robot .
""" for i in range(1, 6))
ACTIONS += """:B a process:AtomicProcess ; process:hasInput :B_robot , :B_x , :B_y .
:B_robot a process:Input ; process:parameterType op:Robot .
:B_x a process:Input ; process:parameterType xsd:string .
:B_y a process:Input ; process:parameterType xsd:string .
:C a process:AtomicProcess ; process:hasOutput :C_out .
:C_out a process:Output ; process:parameterType xsd:string .
"""


def perform(i: int | str) -> str:
    return f"[ a process:Perform ; process:process :A{i} ]"


def write(tmp_path: Path, text: str, name: str = "m.ttl") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def model_of(tmp_path: Path, body: str, extra: str = "") -> m.ProcessModel:
    """Load a model whose composite :Top has `body` as its composedOf."""
    text = HEADER + ACTIONS + f":Top a process:CompositeProcess ; process:composedOf {body} .\n"
    return load([write(tmp_path, text + extra)])


def top(model: m.ProcessModel) -> m.Construct:
    body = model.process(EX + "Top").body
    assert body is not None
    return body


# ------------------------------------------------------------ versions ----
def test_owls_11_rdfxml_and_12_turtle_give_equal_models() -> None:
    a, b = load([DATA / "basic_12.ttl"]), load([DATA / "basic_11.rdf"])
    assert (a.owls_version, b.owls_version) == ("1.2", "1.1")
    assert a.processes == b.processes and len(a.processes) == 4
    for part in ("robots", "locations", "things", "facts", "tick"):
        assert getattr(a.world, part) == getattr(b.world, part), part

    def domain(w: m.World) -> dict:
        return {c: s for c, s in w.superclasses.items()
                if not c.startswith(("http://www.daml.org/", "http://www.w3.org/2003/11/swrl"))}
    assert domain(a.world) == domain(b.world)


def test_basic_model_content() -> None:
    model = load([DATA / "basic_12.ttl"])
    b = "http://example.org/basic#"
    pick, go, notify = (model.process(b + n) for n in ("Pick", "GoTo", "Notify"))
    assert pick.agent == b + "Pick_robot" and pick.requires == (OP + "Arm",)
    assert pick.duration == m.Duration(50) and pick.assumed == ((b + "Pick_held", m.Const(b + "can1")),)
    assert go.duration == m.Duration(0, b + "GoTo_target") and go.skill == "drive"
    assert notify.agent is None and notify.duration == m.Duration(0)
    assert pick.results[0].outputs == ((b + "Pick_held", pick.parameter(b + "Pick_object").var),)
    seq = model.process(b + "Main").body
    go_p, pick_p, check, loop = seq.children
    main_robot = m.Var(b + "Main_robot", OP + "Robot")
    assert go_p.arg(b + "GoTo_robot") == main_robot  # from TheParentPerform
    assert pick_p.arg(b + "Pick_robot") == main_robot  # from Main_go's input, which is Main_robot
    assert pick_p.arg(b + "Pick_object") == m.Const(b + "can1")  # valueData individual
    assert pick_p.arg(b + "Pick_held") == m.Var(b + "Main_pick/Pick_held", b + "Drink")
    assert check.then.arg(b + "Notify_msg") == m.Const("done", m.XSD + "string")
    assert check.orelse.uri == b + "Main_check/else"  # blank node: id from its position
    assert loop.condition == m.Not(m.Atom(m.FINISHED, (m.Const(b + "Pick"),)))


def test_owls_10_is_unsupported(tmp_path: Path) -> None:
    text = HEADER.replace("owl-s/1.2/Process", "owl-s/1.0/Process") + ACTIONS
    with pytest.raises(UnsupportedError, match=r"OWL-S 1\.0 \(use OWL-S 1\.1 or 1\.2\)"):
        load([write(tmp_path, text)])


# ---------------------------------------------------------- constructs ----
LIST_KINDS = {"Sequence": m.Sequence, "Split": m.Split, "Split-Join": m.SplitJoin,
              "Choice": m.Choice, "Any-Order": m.AnyOrder}


@pytest.mark.parametrize("kind", LIST_KINDS)
@pytest.mark.parametrize("length", [1, 2, 5])
def test_list_constructs_of_any_length(tmp_path: Path, kind: str, length: int) -> None:
    items = " ".join(perform(i) for i in range(1, length + 1))
    body = top(model_of(tmp_path, f"[ a process:{kind} ; process:components ( {items} ) ]"))
    assert type(body) is LIST_KINDS[kind]
    assert [c.process for c in body.children] == [EX + f"A{i}" for i in range(1, length + 1)]
    assert [c.uri for c in body.children] == [EX + f"Top/body/{i}" for i in range(1, length + 1)]


def test_objlist_bag_with_first_rest_nil(tmp_path: Path) -> None:
    body = ("[ a process:Split-Join ; process:components [ a process:ControlConstructBag ; "
            f"list:first {perform(1)} ; list:rest [ list:first {perform(2)} ; list:rest list:nil ] ] ]")
    assert [c.process for c in top(model_of(tmp_path, body)).children] == [EX + "A1", EX + "A2"]


PDDL_TRUE = '[ expr:expressionLanguage expr:PDDL ; expr:expressionBody "(op:Robot ?r)" ]'
FIN_A1 = '[ expr:expressionLanguage expr:PDDL ; expr:expressionBody "(finished A1)" ]'


@pytest.mark.parametrize("has_else", [True, False])
def test_if_then_else(tmp_path: Path, has_else: bool) -> None:
    orelse = f"; process:else {perform(2)}" if has_else else ""
    body = top(model_of(tmp_path, f"[ a process:If-Then-Else ; process:ifCondition {FIN_A1} ; "
                                  f"process:then {perform(1)} {orelse} ]"))
    assert isinstance(body, m.IfThenElse) and body.then.process == EX + "A1"
    assert body.condition == m.Atom(m.FINISHED, (m.Const(EX + "A1"),))
    assert (body.orelse.process if has_else else body.orelse) == (EX + "A2" if has_else else None)


@pytest.mark.parametrize("kind, cond, body_p, cls", [
    ("Repeat-While", "whileCondition", "whileProcess", m.RepeatWhile),
    ("Repeat-Until", "untilCondition", "untilProcess", m.RepeatUntil),
])
def test_loops(tmp_path: Path, kind: str, cond: str, body_p: str, cls: type) -> None:
    body = top(model_of(tmp_path, f"[ a process:{kind} ; process:{cond} {FIN_A1} ; "
                                  f"process:{body_p} {perform(1)} ]"))
    assert type(body) is cls and body.body.process == EX + "A1"
    assert body.condition == m.Atom(m.FINISHED, (m.Const(EX + "A1"),))


def test_produce_is_skipped_with_a_warning(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING):
        body = top(model_of(tmp_path, f"[ a process:Sequence ; process:components "
                                      f"( {perform(1)} [ a process:Produce ] ) ]"))
    assert len(body.children) == 1 and "Produce" in caplog.text


def test_recursion_inside_a_loop_is_allowed(tmp_path: Path) -> None:
    body = ("[ a process:Repeat-While ; process:whileCondition " + FIN_A1 +
            " ; process:whileProcess [ a process:Perform ; process:process :Top ] ]")
    assert top(model_of(tmp_path, body)).body.process == EX + "Top"


# ------------------------------------------------------------ performs ----
def binding(to: str, value: str) -> str:
    return f"[ a process:InputBinding ; process:toParam {to} ; {value} ]"


def value_of(var: str, origin: str) -> str:
    return f"process:valueSource [ a process:ValueOf ; process:theVar {var} ; process:fromProcess {origin} ]"


def test_bindings_this_perform_other_perform_and_value_type(tmp_path: Path) -> None:
    body = f"""[ a process:Sequence ; process:components ( :P1 :P2 ) ] .
:P1 a process:Perform ; process:process :C .
:P2 a process:Perform ; process:process :B ; process:hasDataFrom
    {binding(":B_x", value_of(":C_out", ":P1"))} ,
    {binding(":B_y", value_of(":B_x", "process:ThisPerform"))} ,
    {binding(":B_robot", "process:valueType :Mobile")}"""
    p2 = top(model_of(tmp_path, body, ":Mobile rdfs:subClassOf op:Robot .\n")).children[1]
    out = m.Var(EX + "P1/C_out", m.XSD + "string")
    assert p2.arg(EX + "B_x") == out and p2.arg(EX + "B_y") == out
    assert p2.arg(EX + "B_robot") == m.Var(EX + "P2/B_robot", EX + "Mobile")
    assert [uri for uri, _ in p2.args] == [EX + "B_robot", EX + "B_x", EX + "B_y"]


def test_value_type_of_an_undefined_class_for_a_robot_is_a_type_clash(tmp_path: Path) -> None:
    body = f"""[ a process:Perform ; process:process :B ; process:hasDataFrom
    {binding(":B_robot", "process:valueType :Mobil")} ]"""
    with pytest.raises(ModelError, match="t#Mobil, which no loaded ontology defines"):
        model_of(tmp_path, body)


def test_simple_process_is_performed_as_its_realisation(tmp_path: Path) -> None:
    extra = """:S a process:SimpleProcess ; process:realizedBy :A1 ;
    process:hasInput <http://example.org/s#A1_robot> .
<http://example.org/s#A1_robot> a process:Input ; process:parameterType op:Robot .
:Top process:hasInput :Top_r . :Top_r a process:Input ; process:parameterType op:Robot .
"""
    body = ("[ a process:Perform ; process:process :S ; process:hasDataFrom "
            + binding("<http://example.org/s#A1_robot>", value_of(":Top_r", "process:TheParentPerform"))
            + " ]")
    p = top(model_of(tmp_path, body, extra))
    assert p.process == EX + "A1" and p.args == ((EX + "A1_robot", m.Var(EX + "Top_r", OP + "Robot")),)
    assert EX + "S" not in model_of(tmp_path, body, extra).processes


# --------------------------------------------------- agents and names ----
def test_agents_durations_and_ticks(tmp_path: Path) -> None:
    extra = """:Mobile rdfs:subClassOf op:Robot .
:D a process:AtomicProcess ; process:hasInput :D_a , :D_b ; op:agent :D_b ; op:duration 5 .
:D_a a process:Input ; process:parameterType op:Robot .
:D_b a process:Input ; process:parameterType :Mobile .
:E a process:AtomicProcess ; process:hasInput :E_m . :E_m a process:Input ; process:parameterType :Mobile .
:cfg op:tickSeconds 0.5 .
"""
    model = model_of(tmp_path, perform(1), extra)
    assert model.process(EX + "D").agent == EX + "D_b" and model.process(EX + "D").duration.ticks == 10
    assert model.process(EX + "E").agent == EX + "E_m" and model.process(EX + "E").duration.ticks == 20
    assert model.process(EX + "C").agent is None and model.process(EX + "C").duration.ticks == 0


def test_names_are_unique_and_pddl_safe(tmp_path: Path) -> None:
    extra = """<http://other.org/x#A1> a process:AtomicProcess .
:my-proc a process:AtomicProcess ; process:hasInput :p , <http://other.org/x#p> .
:p a process:Input ; process:parameterType xsd:int .
<http://other.org/x#p> a process:Input ; process:parameterType xsd:int .
:a1 a process:AtomicProcess .
"""
    model = model_of(tmp_path, perform(1), extra)
    names = [p.name for p in model.processes.values()]
    assert len({n.lower() for n in names}) == len(names)
    assert all(n[0].isalpha() and n.replace("_", "").isalnum() for n in names)
    assert model.process(EX + "my-proc").name == "my_proc"
    assert sorted(p.name for p in model.process(EX + "my-proc").parameters) == ["p", "p_2"]


def test_undefined_class_warns_once(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    extra = """:F a process:AtomicProcess ; process:hasInput :F_1 , :F_2 .
:F_1 a process:Input ; process:parameterType :Nowhere .
:F_2 a process:Input ; process:parameterType :Nowhere .
"""
    with caplog.at_level(logging.WARNING):
        model = model_of(tmp_path, perform(1), extra)
    assert model.process(EX + "F").parameter(EX + "F_1").type == EX + "Nowhere"
    assert sum("Nowhere" in r.getMessage() for r in caplog.records) == 1


# ------------------------------------------------------- model errors -----
BAD_MODELS = [
    ("unknown construct", "[ a <http://on.cs.unibas.ch/owl-s/1.2/ForEach#ForEach> ]",
     "", UnsupportedError, "of type http://on.cs.unibas.ch/owl-s/1.2/ForEach#ForEach"),
    ("abstract Iterate", "[ a process:Iterate ]", "", UnsupportedError, "Iterate"),
    ("untyped construct", "[ process:process :A1 ]", "", ModelError, "no OWL-S type"),
    ("list without nil", f"[ a process:Sequence ; process:components [ list:first {perform(1)} ] ]",
     "", ModelError, "does not end in nil"),
    ("cyclic list", "[ a process:Sequence ; process:components _:l ]",
     f"_:l list:first {perform(1)} ; list:rest _:l .", ModelError, "cyclic"),
    ("construct contains itself", ":S", ":S a process:Sequence ; process:components ( :S ) .",
     ModelError, "contains itself"),
    ("undefined process", "[ a process:Perform ; process:process :Nope ]", "", ModelError,
     "undefined process <http://example.org/t#Nope>"),
    ("self recursion", "[ a process:Sequence ; process:components ( [ a process:Perform ; "
     "process:process :Top ] ) ]", "", ModelError, "performs itself without a loop construct"),
    ("mutual recursion", "[ a process:Perform ; process:process :Other ]",
     ":Other a process:CompositeProcess ; process:composedOf [ a process:Perform ; process:process :Top ] .",
     ModelError, "performs itself without a loop construct"),
    ("binding to a missing param", ":Q", f":Q a process:Perform ; process:process :A1 ; "
     f"process:hasDataFrom {binding(':B_x', 'process:valueData 3')} .", ModelError,
     "http://example.org/t#Q: Perform binds http://example.org/t#B_x"),
    ("parent param missing", "[ a process:Perform ; process:process :A1 ; process:hasDataFrom "
     f"{binding(':A1_robot', value_of(':Ghost', 'process:TheParentPerform'))} ]", "", ModelError,
     "http://example.org/t#Ghost"),
    ("valueForm", "[ a process:Perform ; process:process :A1 ; process:hasDataFrom "
     + binding(":A1_robot", 'process:valueForm "x"') + " ]", "", UnsupportedError, "valueForm"),
    ("parameterType not a URI", perform(1), ":G a process:AtomicProcess ; process:hasInput :G_x . "
     ":G_x a process:Input ; process:parameterType \"a drink\" .", ModelError, "t#G_x"),
    ("parameterType missing", perform(1), ":G a process:AtomicProcess ; process:hasInput :G_x . "
     ":G_x a process:Input .", ModelError, "t#G_x"),
    ("simple without realisation", perform(1), ":S a process:SimpleProcess .", ModelError,
     "realizedBy"),
    ("two robot inputs", perform(1), ":G a process:AtomicProcess ; process:hasInput :A1_robot , "
     ":A2_robot .", ModelError, "several robot inputs"),
    ("op:agent not an input", perform(1), ":A1 op:agent :B_x .", ModelError, "op:agent"),
    ("no composedOf", perform(1), ":Lone a process:CompositeProcess .", ModelError, "composedOf"),
    ("KIF condition", f"[ a process:If-Then-Else ; process:then {perform(1)} ; process:ifCondition "
     "[ a expr:KIF-Condition ; expr:expressionBody \"(x)\" ] ]", "", UnsupportedError,
     "expression language KIF"),
    ("unknown PDDL predicate", f"[ a process:If-Then-Else ; process:then {perform(1)} ; "
     "process:ifCondition :cond ]", ":cond expr:expressionLanguage expr:PDDL ; "
     "expr:expressionBody \"(flying ?x)\" .", ModelError,
     "http://example.org/t#cond: unknown predicate 'flying'"),
]


@pytest.mark.parametrize("body, extra, error, fragment", [b[1:] for b in BAD_MODELS],
                         ids=[b[0] for b in BAD_MODELS])
def test_bad_models(tmp_path: Path, body: str, extra: str, error: type, fragment: str) -> None:
    with pytest.raises(error) as info:
        model_of(tmp_path, body, extra)
    assert fragment in str(info.value) and "\n" not in str(info.value)


# ---------------------------------------------------------- file input ----
PLAIN = b"@prefix : <http://a.org/x#> .\n:s :p :o .\n"


@pytest.mark.parametrize("name, data, fragment, line", [
    ("empty.ttl", b"  \n", "empty", None),
    ("garbage.ttl", bytes(range(256)), "binary", None),
    ("latin1.ttl", b'@prefix : <http://a.org/x#> .\n:s :p "caf\xe9" .\n', "utf-8", None),
    ("bad.ttl", b"@prefix : <http://a.org/x#> .\n:s :p :o .\n:s :p ;; .\n", "malformed Turtle", 3),
    ("bad.rdf", b"<?xml version='1.0'?>\n<rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-"
                b"syntax-ns#'>\n<rdf:Description>\n</rdf:RDF>\n", "malformed RDF/XML", 4),
    ("bad.nt", b"<http://a/s> <http://a/p> <http://a/o> .\n<http://a/s> <p> o .\n", "N-Triples", 2),
])
def test_bad_files(tmp_path: Path, name: str, data: bytes, fragment: str, line: int | None) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(InputError) as info:
        read_graph([path])
    assert str(path) in str(info.value) and fragment.lower() in str(info.value).lower()
    assert info.value.line == line


def test_missing_path_and_folder_without_rdf(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(InputError, match="no RDF files"):
        read_graph([tmp_path])
    with pytest.raises(InputError, match="no such file"):
        read_graph([tmp_path / "absent.ttl"])


@pytest.mark.parametrize("content", [PLAIN, (DATA / "basic_11.rdf").read_bytes()])
def test_format_is_sniffed_without_extension(tmp_path: Path, content: bytes) -> None:
    (tmp_path / "model").write_bytes(content)
    graph, files = read_graph([tmp_path / "model"])
    assert len(graph) > 0 and files == [str(tmp_path / "model")]


def test_size_cap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path, PLAIN.decode())
    monkeypatch.setenv("OWLSPLAN_MAX_INPUT_BYTES", "10")
    with pytest.raises(InputError, match="more than the limit of 10 bytes"):
        read_graph([path])
    monkeypatch.setenv("OWLSPLAN_MAX_INPUT_BYTES", "lots")
    with pytest.raises(UsageError, match="OWLSPLAN_MAX_INPUT_BYTES"):
        read_graph([path])


SECRET = "OWLSPLAN-SECRET-MARKER-31337"
XML_TAIL = ("<rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-syntax-ns#' xmlns:e='http://e#'>"
            "<rdf:Description rdf:about='http://e#a'><e:p>&x;</e:p></rdf:Description></rdf:RDF>")


@pytest.mark.parametrize("doctype", [
    "<!DOCTYPE rdf:RDF [ <!ENTITY x SYSTEM '{uri}'> ]>",
    "<!DOCTYPE rdf:RDF SYSTEM '{uri}'>",
    "<!DOCTYPE rdf:RDF [ <!ENTITY % p SYSTEM '{uri}'> %p; ]>",
    "<!DOCTYPE rdf:RDF [ <!ENTITY x PUBLIC 'id' '{uri}'> ]>",
])
def test_external_entities_are_never_resolved(tmp_path: Path, doctype: str,
                                              caplog: pytest.LogCaptureFixture) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text(SECRET)
    path = write(tmp_path, "<?xml version='1.0'?>\n" + doctype.format(uri=secret.as_uri()) + XML_TAIL,
                 "xxe.rdf")
    with caplog.at_level(logging.DEBUG), pytest.raises(InputError) as info:
        load([path])
    assert "entity declarations are not allowed" in str(info.value)
    assert SECRET not in str(info.value) and SECRET not in caplog.text


def test_billion_laughs_is_rejected(tmp_path: Path) -> None:
    levels = "".join(f"<!ENTITY x{i} '{('&x' + str(i - 1) + ';') * 10}'>" for i in range(1, 10))
    doctype = f"<!DOCTYPE rdf:RDF [ <!ENTITY x0 'lol'> {levels} <!ENTITY x '&x9;'> ]>"
    path = write(tmp_path, "<?xml version='1.0'?>\n" + doctype + XML_TAIL, "lol.rdf")
    with pytest.raises(InputError, match="entity declarations are not allowed"):
        read_graph([path])


def test_plain_internal_entities_are_expanded(tmp_path: Path) -> None:
    doctype = "<!DOCTYPE rdf:RDF [ <!-- namespaces --> <!ENTITY x 'hello &amp; bye'> ]>"
    path = write(tmp_path, "<?xml version='1.0'?>\n" + doctype + XML_TAIL, "ok.rdf")
    graph, _ = read_graph([path])
    assert [str(o) for o in graph.objects()] == ["hello & bye"]


def test_imports_are_never_fetched(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    given = write(tmp_path, "<http://a.org/other> a <http://www.w3.org/2002/07/owl#Ontology> .",
                  "other.ttl")
    main = write(tmp_path, "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
                 "<http://a.org/main> owl:imports <http://a.org/other#> , <http://a.org/missing> .")
    with caplog.at_level(logging.WARNING):
        read_graph([main, given])
    warnings = [r.getMessage() for r in caplog.records]
    assert warnings == ["owl:imports <http://a.org/missing> not found locally; continuing without it"]


def test_rdflib_log_noise_is_silenced(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    path = write(tmp_path, '@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .\n'
                           '<http://a/s> <http://a/p> "<unclosed"^^rdf:XMLLiteral .\n')
    with caplog.at_level(logging.DEBUG):
        read_graph([path])
    assert not [r for r in caplog.records if r.name.startswith("rdflib")]


def test_world_only_input_replaces_default_world(tmp_path: Path) -> None:
    domain, generated = tmp_path / "domain", tmp_path / "gen"
    domain.mkdir()
    generated.mkdir()
    write(domain, HEADER + ACTIONS, "process.ttl")
    write(domain, HEADER.replace(":AMIGO", ":PICO"), "world.ttl")
    write(generated, HEADER.replace(":AMIGO", ":R7"), "world.ttl")
    assert set(load([domain]).world.robots) == {EX + "AMIGO", EX + "PICO"}
    model = load([generated, domain])
    assert set(model.world.robots) == {EX + "AMIGO", EX + "R7"}
    assert str(domain / "world.ttl") not in model.sources


def test_every_owlsplan_error_is_one_line(tmp_path: Path) -> None:
    path = write(tmp_path, "not turtle at all {{{")
    with pytest.raises(OwlsError) as info:
        load([path])
    assert "\n" not in str(info.value) and str(path) in str(info.value)


# ------------------------------------------------------------- domains ----
DOMAINS = Path(__file__).parent.parent / "domains"
DOMAIN_DIRS = sorted({p.parent for p in DOMAINS.rglob("process.ttl")}) if DOMAINS.exists() else []


@pytest.mark.parametrize("folder", DOMAIN_DIRS, ids=[str(d.relative_to(DOMAINS)) for d in DOMAIN_DIRS])
def test_every_domain_loads(folder: Path) -> None:
    model = load([folder])
    assert model.processes and model.top_level()
