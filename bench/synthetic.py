"""Write large synthetic OWL-S 1.2 models (Turtle) for compile benchmarks.

`synthetic_model(atomic, composite)` makes `atomic` arbitrary robot actions and
`composite` composites, each a construct (cycling through Sequence,
Split-Join, Choice, Any-Order, If-Then-Else, Repeat-While) over four atomic
performs, plus one top-level composite that performs every composite in a
Sequence. The world is the seed's: AMIGO and PICO.
"""

from __future__ import annotations

PREFIXES = """@prefix process: <http://www.daml.org/services/owl-s/1.2/Process.owl#> .
@prefix expr: <http://www.daml.org/services/owl-s/1.2/generic/Expression.owl#> .
@prefix list: <http://www.daml.org/services/owl-s/1.2/generic/ObjectList.owl#> .
@prefix op: <http://owlsplan.org/vocab#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix : <http://example.org/synthetic#> .
"""

WORLD = """
:AMIGO a op:Robot ; op:at :start ; op:speed 1.0 ;
    op:hasActuator :amigo_arm_l, :amigo_arm_r, :amigo_base ; op:hasSensor :amigo_kinect .
:amigo_arm_l a op:Arm . :amigo_arm_r a op:Arm . :amigo_base a op:Base . :amigo_kinect a op:Kinect .
:PICO a op:Robot ; op:at :start ; op:speed 1.0 ;
    op:hasActuator :pico_tray, :pico_base ; op:hasSensor :pico_kinect .
:pico_tray a op:Tray . :pico_base a op:Base . :pico_kinect a op:Kinect .
:start a op:Location ; op:x 0.0 ; op:y 0.0 .
"""

KINDS = ("Sequence", "Split-Join", "Choice", "Any-Order", "If-Then-Else", "Repeat-While")


def _atomic(i: int) -> str:
    return (f":A{i} a process:AtomicProcess ; process:hasInput :A{i}_r ; op:duration 10.0 .\n"
            f":A{i}_r a process:Input ; process:parameterType op:Robot .\n")


def _perform(tag: str, atomic: int) -> str:
    return f":{tag} a process:Perform ; process:process :A{atomic} .\n"


def _list(tags: list[str], name: str) -> tuple[str, str]:
    """A ControlConstructList over the given construct tags."""
    out, nodes = "", [f"{name}_l{k}" for k in range(len(tags))]
    for k, tag in enumerate(tags):
        rest = f":{nodes[k + 1]}" if k + 1 < len(tags) else "list:nil"
        out += f":{nodes[k]} a process:ControlConstructList ; list:first :{tag} ; list:rest {rest} .\n"
    return out, f":{nodes[0]}"


def _composite(j: int, atomics: list[int]) -> str:
    kind, name = KINDS[j % len(KINDS)], f"C{j}"
    used = {"If-Then-Else": 2, "Repeat-While": 1}.get(kind, len(atomics))
    tags = [f"{name}_p{k}" for k in range(used)]
    out = "".join(_perform(t, a) for t, a in zip(tags, atomics, strict=False))
    cond = (f'[ a expr:PDDL-Condition ; expr:expressionLanguage expr:PDDL ; '
            f'expr:expressionBody "(not (finished A{atomics[0]}))" ]')
    if kind == "If-Then-Else":
        body = f":{name}_b a process:If-Then-Else ; process:ifCondition {cond} ; " \
               f"process:then :{tags[0]} ; process:else :{tags[1]} .\n"
    elif kind == "Repeat-While":
        body = f":{name}_b a process:Repeat-While ; process:whileCondition {cond} ; " \
               f"process:whileProcess :{tags[0]} .\n"
    else:
        lst, head = _list(tags, name)
        body = lst + f":{name}_b a process:{kind} ; process:components {head} .\n"
    return out + body + f":{name} a process:CompositeProcess ; process:composedOf :{name}_b .\n"


def synthetic_model(atomic: int = 2000, composite: int = 500) -> str:
    """Turtle text of a synthetic model with the given process counts."""
    parts = [PREFIXES, WORLD]
    parts += [_atomic(i) for i in range(atomic)]
    for j in range(composite):
        parts.append(_composite(j, [(4 * j + k) % atomic for k in range(4)]))
    tags = [f"top_p{j}" for j in range(composite)]
    parts += [f":{t} a process:Perform ; process:process :C{j} .\n" for j, t in enumerate(tags)]
    lst, head = _list(tags, "top")
    parts += [lst, f":top_b a process:Sequence ; process:components {head} .\n",
              ":Top a process:CompositeProcess ; process:composedOf :top_b .\n"]
    return "".join(parts)
