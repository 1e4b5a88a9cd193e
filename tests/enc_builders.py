"""Models for encoding tests: every construct over n arbitrary actions, plus conditions."""

from __future__ import annotations

from dataclasses import replace

from builders import EX, OP, action, composite, default_world, perform

from compiler import model as m

LIST_KINDS = {"sequence": m.Sequence, "split": m.Split, "splitjoin": m.SplitJoin,
              "choice": m.Choice, "anyorder": m.AnyOrder}
DOOR, OPEN = EX + "door", EX + "Open"


def finished_any(proc: m.AtomicProcess) -> m.Atom:
    """finished(P) with only the process: some execution of P finished."""
    return m.Atom(m.FINISHED, (m.Const(proc.uri),))


def model_of(body: m.Construct, actions: list[m.AtomicProcess], robots: int = 2,
             door_open: bool | None = None) -> tuple[m.ProcessModel, m.Goal]:
    """A model whose goal composite `test` has `body`; optionally a door thing (open or not)."""
    model = m.ProcessModel(world=default_world(robots))
    for a in actions:
        model.processes[a.uri] = a
    if door_open is not None:
        types = frozenset({OPEN}) if door_open else frozenset()
        model.world.things[DOOR] = m.Thing(DOOR, "door", types | {OP + "Thing"})
    top = composite("test", body)
    model.processes[top.uri] = top
    return model, m.Goal(top.uri)


def list_construct(kind: str, n: int, seconds: float = 10.0) -> tuple[m.ProcessModel, m.Goal]:
    """`kind`(a1..an) over n distinct one-robot actions."""
    acts = [action(f"A{i}", seconds) for i in range(1, n + 1)]
    body = LIST_KINDS[kind](EX + kind, tuple(perform(a, f"p{i}") for i, a in enumerate(acts)))
    return model_of(body, acts)


def if_then_else(door_open: bool) -> tuple[m.ProcessModel, m.Goal]:
    """If door is Open then A_then else A_else."""
    then, orelse = action("A_then"), action("A_else")
    cond = m.Atom(OPEN, (m.Const(DOOR),))
    body = m.IfThenElse(EX + "ite", cond, perform(then, "pt"), perform(orelse, "pe"))
    return model_of(body, [then, orelse], door_open=door_open)


def repeat_while(already_finished: bool) -> tuple[m.ProcessModel, m.Goal]:
    """Repeat-While(not finished(A1), A1); A1 may be reported finished already."""
    a1 = action("A1")
    body = m.RepeatWhile(EX + "while", m.Not(finished_any(a1)), perform(a1, "p1"))
    model, goal = model_of(body, [a1])
    if already_finished:
        model.world.facts.add(finished_any(a1))
    return model, goal


def repeat_until() -> tuple[m.ProcessModel, m.Goal]:
    """Repeat-Until(finished(A1), A1): the body runs at least once."""
    a1 = action("A1")
    body = m.RepeatUntil(EX + "until", finished_any(a1), perform(a1, "p1"))
    return model_of(body, [a1])


def capability() -> tuple[m.ProcessModel, m.Goal]:
    """Sequence(Pick needs an Arm, Look needs a Camera)."""
    pick, look = action("Pick", 5, requires=("Arm",)), action("Look", 5, requires=("Camera",))
    body = m.Sequence(EX + "seq", (perform(pick, "pick"), perform(look, "look")))
    return model_of(body, [pick, look])


def travel() -> tuple[m.ProcessModel, m.Goal]:
    """Drive (needs an Arm, so AMIGO) to `near` (3 m at 1 m/s) then 5 s of work."""
    drive = action("Drive", 5, requires=("Arm",), travel=True)
    body = m.Sequence(EX + "seq", (perform(drive, "go", to=m.Const(EX + "near")),))
    return model_of(body, [drive])


def shared_robot() -> tuple[m.ProcessModel, m.Goal]:
    """Split-Join(A1(?r), A2(?r)) with one variable: both steps by the same robot."""
    a1, a2 = action("A1"), action("A2")
    r = m.Var(EX + "shared_robot", OP + "Robot")
    body = m.SplitJoin(EX + "sj", (perform(a1, "p1", robot=r), perform(a2, "p2", robot=r)))
    return model_of(body, [a1, a2])


def arm_and(other: str, requires: tuple[str, ...] = ()) -> tuple[m.ProcessModel, m.Goal]:
    """Split-Join(Pick needs an Arm, `other`) with AMIGO alone."""
    pick, second = action("Pick", 5, requires=("Arm",)), action(other, 5, requires=requires)
    body = m.SplitJoin(EX + "sj", (perform(pick, "pick"), perform(second, "other")))
    return model_of(body, [pick, second], robots=1)


def two_rounds() -> tuple[m.ProcessModel, m.Goal]:
    """Split-Join(Round, Round); Round(?r) = Any-Order(A1(?r), A2(?r)): one lock per Round."""
    a1, a2 = action("A1"), action("A2")
    r = m.Parameter(EX + "Round_robot", "robot", OP + "Robot", m.Role.INPUT)
    body = m.AnyOrder(EX + "any", (perform(a1, "p1", robot=r.var), perform(a2, "p2", robot=r.var)))
    rnd = composite("Round", body, (r,))
    model, goal = model_of(m.SplitJoin(EX + "sj", (m.Perform(EX + "r1", process=rnd.uri),
                                                   m.Perform(EX + "r2", process=rnd.uri))),
                           [a1, a2])
    model.processes[rnd.uri] = rnd
    return model, goal


def order_flow() -> tuple[m.ProcessModel, m.Goal]:
    """Sequence(TakeOrder -> ?k, Serve(?k)); TakeOrder's output is Ask's (assumed: tea)."""
    kind = EX + "Kind"
    ask, serve = action("Ask"), action("Serve")
    answer = m.Parameter(EX + "Ask_answer", "answer", kind, m.Role.OUTPUT)
    ask = replace(ask, parameters=ask.parameters + (answer,), assumed=((answer.uri, m.Const(EX + "tea")),))
    wanted = m.Parameter(EX + "Serve_kind", "kind", kind, m.Role.INPUT)
    serve = replace(serve, parameters=serve.parameters + (wanted,))
    order = m.Parameter(EX + "TakeOrder_order", "order", kind, m.Role.OUTPUT)
    heard = m.Var(EX + "ask/answer", kind)
    take = replace(composite("TakeOrder", perform(ask, "ask", answer=heard), (order,)),
                   results=(m.Result(outputs=((order.uri, heard),)),))
    k = m.Var(EX + "k", kind)
    body = m.Sequence(EX + "seq", (m.Perform(EX + "take", take.uri, ((order.uri, k),)),
                                   perform(serve, "serve", kind=k)))
    model, goal = model_of(body, [ask, serve])
    model.processes[take.uri] = take
    for drink in ("tea", "coffee"):
        model.world.things[EX + drink] = m.Thing(EX + drink, drink, frozenset({kind}))
    return model, goal


def every_construct() -> dict[str, tuple[m.ProcessModel, m.Goal]]:
    """One model per construct (list constructs with 1, 2 and 5 children)."""
    out = {f"{k}{n}": list_construct(k, n) for k in LIST_KINDS for n in (1, 2, 5)}
    out |= {"if_true": if_then_else(True), "if_false": if_then_else(False),
            "while": repeat_while(False), "until": repeat_until(), "capability": capability(),
            "travel": travel(), "shared": shared_robot()}
    return out
