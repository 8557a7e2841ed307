"""Hypothesis strategies for small random *valid* `.sc` theories, generated as text.

The differential tests feed the text through the whole pipeline (parser, checker, compiler,
clingo) and compare with the oracle. Besides the text, every generated theory keeps a small
model of itself (`GenTheory`): its ground actions and an evaluator of the generated formulas
that is independent of the checker, used to keep state constraints true in `s0` and to
evaluate projection queries.

Shape (kept small so breadth-first search is instant):

* 1-2 object sorts of 1-3 constants, sometimes an integer sort `lvl = 0..K`;
* 1-4 fluents (0- or 1-ary), sometimes a functional fluent `n : lvl` (0- or 1-ary) with
  `n = n + 1`, `n = n - 1`, `n = k` and `n = X` effects, sometimes a rigid with facts;
* 1-4 actions with 0-1 parameters;
* effect axioms with conditions (literals, conjunctions, disjunctions, negation, equality,
  membership, sometimes a quantifier, sometimes a variable free only in the condition);
* optional precondition axioms; successor state axioms instead of effect axioms for some
  fluents (relational and functional); a state constraint true in `s0`; initial literals in
  several written forms; a goal.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from hypothesis import strategies as st

Value = str | int
GroundAtom = tuple[str, tuple[Value, ...]]
Fml = tuple[Any, ...]  # formula model, see `render` / `evaluate`
ArgT = tuple[str, Value] | None  # ("c", value) | ("v", name) | None (0-ary)

OBJ_CONSTS = {"s1": ("c1", "c2", "c3"), "s2": ("d1", "d2", "d3")}


@dataclass(frozen=True)
class FluentM:
    name: str
    arg: str | None  # sort name of the argument (None: 0-ary)
    value: str | None = None  # functional: value sort name
    ssa: bool = False  # defined by a successor state axiom


@dataclass(frozen=True)
class ActionM:
    name: str
    arg: str | None


@dataclass
class GenTheory:
    """A generated theory: its text and a model of it."""

    text: str
    sorts: dict[str, tuple[Value, ...]]
    fluents: tuple[FluentM, ...]
    actions: tuple[ActionM, ...]
    rigid_facts: frozenset[GroundAtom] = frozenset()
    rigids: dict[str, str] = field(default_factory=dict)  # rigid name -> argument sort
    init_true: frozenset[GroundAtom] = frozenset()
    init_values: dict[GroundAtom, Value] = field(default_factory=dict)

    def ground_actions(self) -> tuple[str, ...]:
        out: list[str] = []
        for act in self.actions:
            if act.arg is None:
                out.append(act.name)
            else:
                out.extend(f"{act.name}({v})" for v in self.sorts[act.arg])
        return tuple(out)

    def fluent(self, name: str) -> FluentM:
        return next(f for f in self.fluents if f.name == name)

    def __repr__(self) -> str:  # hypothesis prints the falsifying example: show the text
        return f"GenTheory(text=\n{self.text})"


# --------------------------------------------------------------------------- formula model
#
# ("lit", name, arg)                 fluent or rigid atom
# ("fcmp", name, arg, op, int)       functional fluent compared with an integer
# ("veq", var, op, const)            variable (=|!=) constant
# ("vin", var, (consts...))          variable in {consts}
# ("bool", b)
# ("not", f) ("and", f, g) ("or", f, g) ("imp", f, g) ("iff", f, g)
# ("q", "exists"|"forall", var, sort, f)
# ("raw", text)                      pre-rendered (action equalities in SSAs); not evaluable


def _arg_text(arg: ArgT) -> str:
    assert arg is not None
    return str(arg[1])


def _app(name: str, arg: ArgT, sit: str) -> str:
    args = [] if arg is None else [_arg_text(arg)]
    if sit:
        args.append(sit)
    return f"{name}({', '.join(args)})" if args else name


def render(f: Fml, sit: str = "", rigid: frozenset[str] = frozenset()) -> str:
    """`.sc` text of a formula model; `sit` ("" or "S") is the fluents' situation argument."""
    tag = f[0]
    if tag == "lit":
        return _app(f[1], f[2], "" if f[1] in rigid else sit)
    if tag == "fcmp":
        return f"{_app(f[1], f[2], sit)} {f[3]} {f[4]}"
    if tag == "veq":
        return f"{f[1]} {f[2]} {f[3]}"
    if tag == "vin":
        return f"{f[1]} in {{{', '.join(str(v) for v in f[2])}}}"
    if tag == "bool":
        return "true" if f[1] else "false"
    if tag == "not":
        return f"~{_wrap(f[1], sit, rigid)}"
    if tag in ("and", "or", "imp", "iff"):
        op = {"and": "&", "or": "|", "imp": "->", "iff": "<->"}[tag]
        return f"{_wrap(f[1], sit, rigid)} {op} {_wrap(f[2], sit, rigid)}"
    if tag == "q":
        names, body = [f[2]], f[4]
        while (len(f) > 5 and f[5] and body[0] == "q" and body[1] == f[1]
               and body[3] == f[3]):
            names.append(body[2])  # `exists Z0, Z1: s1. ...`
            body = body[4]
        return f"({f[1]} {', '.join(names)}: {f[3]}. {render(body, sit, rigid)})"
    if tag == "raw":
        return str(f[1])
    raise AssertionError(tag)


def _wrap(f: Fml, sit: str, rigid: frozenset[str]) -> str:
    text = render(f, sit, rigid)
    if f[0] in ("lit", "bool", "q", "raw") or (f[0] == "not" and f[1][0] == "lit"):
        return text
    return f"({text})"


def _arg_value(arg: ArgT, env: Mapping[str, Value]) -> tuple[Value, ...]:
    if arg is None:
        return ()
    return (env[str(arg[1])],) if arg[0] == "v" else (arg[1],)


def evaluate(
    gen: GenTheory,
    f: Fml,
    true: frozenset[GroundAtom] | set[GroundAtom],
    values: Mapping[GroundAtom, Value],
    env: Mapping[str, Value] | None = None,
) -> bool:
    """Evaluate a formula model in a state given as true atoms and functional values."""
    env = dict(env or {})
    tag = f[0]
    if tag == "lit":
        atom = (f[1], _arg_value(f[2], env))
        if f[1] in gen.rigids:
            return atom in gen.rigid_facts
        return atom in true
    if tag == "fcmp":
        value = values[(f[1], _arg_value(f[2], env))]
        assert isinstance(value, int)
        return {
            "=": value == f[4],
            "!=": value != f[4],
            "<": value < f[4],
            "<=": value <= f[4],
            ">": value > f[4],
            ">=": value >= f[4],
        }[f[3]]
    if tag == "veq":
        return (env[f[1]] == f[3]) == (f[2] == "=")
    if tag == "vin":
        return env[f[1]] in f[2]
    if tag == "bool":
        return bool(f[1])
    if tag == "not":
        return not evaluate(gen, f[1], true, values, env)
    if tag == "and":
        return evaluate(gen, f[1], true, values, env) and evaluate(gen, f[2], true, values, env)
    if tag == "or":
        return evaluate(gen, f[1], true, values, env) or evaluate(gen, f[2], true, values, env)
    if tag == "imp":
        return (not evaluate(gen, f[1], true, values, env)) or evaluate(
            gen, f[2], true, values, env
        )
    if tag == "iff":
        return evaluate(gen, f[1], true, values, env) == evaluate(gen, f[2], true, values, env)
    if tag == "q":
        domain = [v for v in gen.sorts[f[3]]
                  if all(v in gen.sorts[s] for s in _positions(gen, f[4], f[2]))]
        results = (evaluate(gen, f[4], true, values, {**env, f[2]: v}) for v in domain)
        return all(results) if f[1] == "forall" else any(results)
    raise AssertionError(f"cannot evaluate {tag}")


def _positions(gen: GenTheory, f: Fml, var: str) -> set[str]:
    """The sorts of the argument positions `var` fills in `f` (its range is their
    intersection with its quantifier's sort)."""
    tag = f[0]
    if tag in ("lit", "fcmp"):
        if f[2] != ("v", var):
            return set()
        if f[1] in gen.rigids:
            return {gen.rigids[f[1]]}
        sort = gen.fluent(f[1]).arg
        return {sort} if sort else set()
    if tag == "not":
        return _positions(gen, f[1], var)
    if tag in ("and", "or", "imp", "iff"):
        return _positions(gen, f[1], var) | _positions(gen, f[2], var)
    if tag == "q":
        return set() if f[2] == var else _positions(gen, f[4], var)
    return set()


def sorted_vars(f: Fml) -> set[str]:
    """Variables that fill an argument position (so their sort is known) somewhere in f."""
    tag = f[0]
    if tag in ("lit", "fcmp"):
        arg = f[2]
        return {str(arg[1])} if arg is not None and arg[0] == "v" else set()
    if tag == "not":
        return sorted_vars(f[1])
    if tag in ("and", "or", "imp", "iff"):
        return sorted_vars(f[1]) | sorted_vars(f[2])
    if tag == "q":
        return sorted_vars(f[4]) - {f[2]}
    return set()


def free_vars(f: Fml) -> set[str]:
    tag = f[0]
    if tag in ("lit", "fcmp"):
        arg = f[2]
        return {str(arg[1])} if arg is not None and arg[0] == "v" else set()
    if tag in ("veq", "vin"):
        return {f[1]}
    if tag == "not":
        return free_vars(f[1])
    if tag in ("and", "or", "imp", "iff"):
        return free_vars(f[1]) | free_vars(f[2])
    if tag == "q":
        return free_vars(f[4]) - {f[2]}
    return set()


# --------------------------------------------------------------------------- generation


@dataclass
class _Sig:
    """What formulas may mention."""

    sorts: dict[str, tuple[Value, ...]]
    obj_sorts: tuple[str, ...]
    relational: tuple[FluentM, ...]
    functional: tuple[FluentM, ...]
    rigids: tuple[tuple[str, str], ...]  # (name, sort)


def _compatible(sorts: Mapping[str, tuple[Value, ...]], one: str | None,
                two: str | None) -> bool:
    """Two argument sorts a variable may fill both (same sort, or overlapping object sorts)."""
    if one is None or two is None:
        return False
    if one == two:
        return True
    if "lvl" in (one, two):
        return False
    return bool(set(sorts[one]) & set(sorts[two]))


def _arg_for(draw: Any, sig: _Sig, sort: str | None, scope: Mapping[str, str]) -> ArgT:
    if sort is None:
        return None
    # a variable may fill a position of another, overlapping sort: its range is then the
    # intersection. Not P, the head variable of a successor state axiom (that would leave
    # the axiom defining only part of the fluent).
    candidates = [name for name, s in scope.items()
                  if s == sort or (name != "P" and _compatible(sig.sorts, s, sort))]
    if candidates and draw(st.booleans()):
        return ("v", draw(st.sampled_from(sorted(candidates))))
    return ("c", draw(st.sampled_from(sig.sorts[sort])))


def _leaf(draw: Any, sig: _Sig, scope: Mapping[str, str]) -> Fml:
    options = ["lit", "lit", "lit"]
    if sig.functional:
        options += ["fcmp", "fcmp"]
    if scope:
        options += ["veq", "vin"]
    if sig.rigids:
        options.append("rigid")
    options.append("bool")
    kind = draw(st.sampled_from(options))
    if kind == "lit":
        fl = draw(st.sampled_from(sig.relational))
        return ("lit", fl.name, _arg_for(draw, sig, fl.arg, scope))
    if kind == "fcmp":
        fl = draw(st.sampled_from(sig.functional))
        assert fl.value is not None
        values = sig.sorts[fl.value]
        op = draw(st.sampled_from(["=", "!=", "<", "<=", ">", ">="]))
        k = draw(st.sampled_from(values))
        return ("fcmp", fl.name, _arg_for(draw, sig, fl.arg, scope), op, k)
    if kind == "rigid":
        name, sort = draw(st.sampled_from(sig.rigids))
        return ("lit", name, _arg_for(draw, sig, sort, scope))
    if kind == "veq":
        var = draw(st.sampled_from(sorted(scope)))
        return ("veq", var, draw(st.sampled_from(["=", "!="])),
                draw(st.sampled_from(sig.sorts[scope[var]])))
    if kind == "vin":
        var = draw(st.sampled_from(sorted(scope)))
        consts = draw(st.lists(st.sampled_from(sig.sorts[scope[var]]), min_size=1,
                               max_size=2, unique=True))
        return ("vin", var, tuple(consts))
    return ("bool", draw(st.booleans()))


def _formula(draw: Any, sig: _Sig, scope: Mapping[str, str], depth: int,
             quant: bool = True) -> Fml:
    if depth <= 0 or draw(st.integers(0, 2)) == 0:
        return _leaf(draw, sig, scope)
    options = ["not", "and", "and", "or", "or", "imp", "iff"]
    if quant and sig.obj_sorts:
        options.append("q")
    kind = draw(st.sampled_from(options))
    if kind == "not":
        return ("not", _formula(draw, sig, scope, depth - 1, quant))
    if kind == "q":
        sort = draw(st.sampled_from(sig.obj_sorts))
        var = f"Z{len([v for v in scope if v.startswith('Z')])}"
        inner = {**scope, var: sort}
        body = _formula(draw, sig, inner, depth - 1, quant)
        if var not in free_vars(body):  # make the quantifier matter
            fl = [f for f in sig.relational if f.arg == sort]
            if fl:
                body = ("and", ("lit", fl[0].name, ("v", var)), body)
        return ("q", draw(st.sampled_from(["exists", "forall"])), var, sort, body,
                draw(st.booleans()))
    return (kind, _formula(draw, sig, scope, depth - 1, quant),
            _formula(draw, sig, scope, depth - 1, quant))


def _action_term(act: ActionM, arg: ArgT) -> str:
    return act.name if act.arg is None else f"{act.name}({_arg_text(arg)})"


@st.composite
def theories(draw: Any, ssa: bool = True, functional: bool = True,
             constraints: bool = True) -> GenTheory:
    """A small random valid theory (text + model)."""
    lines: list[str] = ["% generated by tests/strategies.py"]
    n_obj = draw(st.integers(1, 2))
    sorts: dict[str, tuple[Value, ...]] = {}
    obj_sorts: list[str] = []
    for i in range(n_obj):
        name = f"s{i + 1}"
        size = draw(st.integers(1, 3))
        sorts[name] = OBJ_CONSTS[name][:size]
        if i == 1 and draw(st.booleans()):
            # overlapping sorts: some constants of s1 (and maybe one of its own)
            shared = draw(st.lists(st.sampled_from(sorts["s1"]), min_size=1, unique=True))
            own = ("d1",) if draw(st.booleans()) else ()
            sorts[name] = tuple(sorted(shared)) + own
        obj_sorts.append(name)
        lines.append(f"sort {name} = {{{', '.join(str(v) for v in sorts[name])}}}.")
    has_lvl = functional and draw(st.integers(0, 2)) > 0
    if has_lvl:
        top = draw(st.integers(1, 3))
        sorts["lvl"] = tuple(range(top + 1))
        lines.append(f"sort lvl = 0..{top}.")

    # fluents
    n_rel = draw(st.integers(1, 4 if not has_lvl else 3))
    fluents: list[FluentM] = []
    for i in range(n_rel):
        arg = draw(st.sampled_from([None, *obj_sorts]))
        use_ssa = ssa and draw(st.integers(0, 3)) == 0
        fluents.append(FluentM(f"f{i + 1}", arg, None, use_ssa))
    if has_lvl:
        arg = draw(st.sampled_from([None, None, *obj_sorts]))
        fluents.append(FluentM("n", arg, "lvl", ssa and draw(st.integers(0, 3)) == 0))
    for fl in fluents:
        args = f"({fl.arg})" if fl.arg else ""
        value = f" : {fl.value}" if fl.value else ""
        lines.append(f"fluent {fl.name}{args}{value}.")
    rigids: list[tuple[str, str]] = []
    rigid_facts: set[GroundAtom] = set()
    if draw(st.integers(0, 3)) == 0:
        sort = draw(st.sampled_from(obj_sorts))
        rigids.append(("r1", sort))
        lines.append(f"rigid r1({sort}).")
        facts = draw(st.lists(st.sampled_from(sorts[sort]), unique=True, max_size=3))
        for v in facts:
            rigid_facts.add(("r1", (v,)))
            lines.append(f"r1({v}).")

    # actions
    n_act = draw(st.integers(1, 4))
    actions: list[ActionM] = []
    arg_sorts = [None, *obj_sorts] + (["lvl"] if has_lvl else [])
    for i in range(n_act):
        actions.append(ActionM(f"a{i + 1}", draw(st.sampled_from(arg_sorts))))
    for act in actions:
        lines.append(f"action {act.name}{f'({act.arg})' if act.arg else ''}.")

    relational = tuple(f for f in fluents if f.value is None)
    func = tuple(f for f in fluents if f.value is not None)
    sig = _Sig(sorts, tuple(obj_sorts), relational, func, tuple(rigids))
    rigid_names = frozenset(name for name, _ in rigids)

    # effect axioms; `produced` collects ground literals some action may make true
    produced: list[Fml] = []
    effect_fluents = [f for f in fluents if not f.ssa]
    if effect_fluents:
        for act in actions:
            for _ in range(draw(st.sampled_from([1, 1, 2, 0]))):
                lines.append(_effect_axiom(draw, sig, act, effect_fluents, rigid_names,
                                           produced))

    # successor state axioms
    for fl in fluents:
        if fl.ssa:
            lines.append(_ssa(draw, sig, fl, actions, rigid_names))
            produced.extend(_all_literals(sig, fl))

    # precondition axioms (after the effects: some depend on what an action can achieve)
    poss_lines: list[str] = []
    for act in actions:
        if draw(st.integers(0, 2)) == 0:
            scope = {"X": act.arg} if act.arg else {}
            head = _action_term(act, ("v", "X"))
            sit = draw(st.sampled_from(["", "S"]))
            body = _formula(draw, sig, scope, draw(st.integers(0, 2)))
            if produced and draw(st.booleans()):
                body = draw(st.sampled_from(produced))  # needs an earlier step
                if draw(st.booleans()):
                    body = ("and", body, _formula(draw, sig, scope, 1))
            poss_lines.append(f"poss({head}, S) <-> {render(body, sit, rigid_names)}.")

    lines.extend(poss_lines)

    # initial situation
    init_true: set[GroundAtom] = set()
    init_values: dict[GroundAtom, Value] = {}
    for fl in fluents:
        atoms = [(fl.name, ())] if fl.arg is None else [(fl.name, (v,)) for v in sorts[fl.arg]]
        if fl.value is None:
            truth = {a: draw(st.booleans()) for a in atoms}
            init_true.update(a for a, t in truth.items() if t)
            lines.extend(_initial_relational(draw, fl, truth))
        else:
            vals = {a: draw(st.sampled_from(sorts[fl.value])) for a in atoms}
            init_values.update(vals)
            lines.extend(_initial_functional(draw, fl, vals))

    gen = GenTheory("", sorts, tuple(fluents), tuple(actions), frozenset(rigid_facts),
                    dict(rigids), frozenset(init_true), init_values)

    # state constraint, true in s0
    if constraints and draw(st.integers(0, 2)) == 0:
        if draw(st.integers(0, 2)) != 2:
            # a mutual exclusion ~(l1 & l2), like the glasshouse's shower and doors
            one, two = _leaf(draw, sig, {}), _leaf(draw, sig, {})
            if evaluate(gen, ("and", one, two), gen.init_true, gen.init_values):
                two = ("not", two)
            phi = ("not", ("and", one, two))
        else:
            phi = _formula(draw, sig, {}, 2)
            if not evaluate(gen, phi, gen.init_true, gen.init_values):
                phi = ("not", phi)
        lines.append(f"always {render(phi, '', rigid_names)}.")

    # goal(s)
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 0]))):
        achievable = [lit for lit in produced
                      if not evaluate(gen, lit, gen.init_true, gen.init_values)]
        if achievable and draw(st.integers(0, 3)) != 3:
            # literals some effect can make true, at least one false in s0
            lits = [draw(st.sampled_from(achievable))]
            pool = achievable if draw(st.booleans()) else produced
            for extra in draw(st.lists(st.sampled_from(pool), max_size=3)):
                if extra[0] == "fcmp" and any(x[:3] == extra[:3] for x in lits):
                    continue  # n = 1 & n = 2
                negation = extra[1] if extra[0] == "not" else ("not", extra)
                if negation not in lits and extra not in lits:
                    lits.append(extra)
            phi = lits[0]
            for lit in lits[1:]:
                phi = ("and", phi, lit)
        elif draw(st.booleans()):  # conjunction of literals: the usual planning goal
            lits = []
            for _ in range(draw(st.integers(1, 3))):
                leaf = _leaf(draw, sig, {})
                lits.append(leaf if draw(st.integers(0, 2)) else ("not", leaf))
            phi = lits[0]
            for lit in lits[1:]:
                phi = ("and", phi, lit)
        else:
            phi = _formula(draw, sig, {}, 2)
        lines.append(f"goal {render(phi, '', rigid_names)}.")

    gen.text = "\n".join(lines) + "\n"
    return gen


def _all_literals(sig: _Sig, fl: FluentM, positive: bool | None = None,
                  arg: ArgT | str = "all") -> list[Fml]:
    """Ground literals of `fl` (all atoms, or the one named by a constant `arg`)."""
    if fl.arg is None:
        args: list[ArgT] = [None]
    elif arg != "all" and isinstance(arg, tuple) and arg[0] == "c":
        args = [arg]
    else:
        args = [("c", v) for v in sig.sorts[fl.arg]]
    out: list[Fml] = []
    for a in args:
        if fl.value is not None:
            out.extend(("fcmp", fl.name, a, "=", k) for k in sig.sorts[fl.value])
            continue
        if positive in (True, None):
            out.append(("lit", fl.name, a))
        if positive in (False, None):
            out.append(("not", ("lit", fl.name, a)))
    return out


def _effect_axiom(draw: Any, sig: _Sig, act: ActionM, fluents: list[FluentM],
                  rigid: frozenset[str], produced: list[Fml]) -> str:
    scope: dict[str, str] = {"X": act.arg} if act.arg else {}
    free: dict[str, str] = {}  # variables free in the effects (for every value)
    chosen = draw(st.lists(st.sampled_from(fluents), min_size=1, max_size=2,
                           unique_by=lambda f: f.name))
    effects: list[str] = []
    for fl in chosen:
        arg: ArgT = None
        if fl.arg is not None:
            options = ["const", "free"]
            if _compatible(sig.sorts, act.arg, fl.arg):
                options += ["param", "param"]
            how = draw(st.sampled_from(options))
            if how == "param":
                arg = ("v", "X")
            elif how == "free":
                var = "Y" if fl.arg == "s1" else "V"
                free[var] = fl.arg
                arg = ("v", var)
            else:
                arg = ("c", draw(st.sampled_from(sig.sorts[fl.arg])))
        target = _app(fl.name, arg, "")
        if fl.value is None:
            positive = draw(st.booleans())
            effects.append(target if positive else f"~{target}")
            produced.extend(_all_literals(sig, fl, positive, arg))
        else:
            produced.extend(_all_literals(sig, fl, None, arg))
            top = max(int(v) for v in sig.sorts[fl.value])
            options = [f"{target} + 1", f"{target} - 1",
                       str(draw(st.integers(0, top)))]
            if act.arg == fl.value:
                options.append("X")
            effects.append(f"{target} = {draw(st.sampled_from(options))}")
    text = f"{_action_term(act, ('v', 'X'))} causes {' & '.join(effects)}"
    roll = draw(st.integers(0, 5))
    if roll >= 3:
        cond_scope = {**scope, **free}
        phi = _formula(draw, sig, cond_scope, draw(st.sampled_from([0, 1, 1, 2])))
        if roll == 5:
            # a variable free only in the condition: for some value of it
            sort = draw(st.sampled_from(sig.obj_sorts))
            fl_of = [f for f in sig.relational if f.arg == sort]
            if fl_of:
                var = "W"
                lit: Fml = ("lit", fl_of[0].name, ("v", var))
                if draw(st.booleans()):
                    lit = ("not", lit)
                phi = ("and", lit, phi)
        text += f" if {render(phi, '', rigid)}"
    return text + "."


def _ssa(draw: Any, sig: _Sig, fl: FluentM, actions: list[ActionM],
         rigid: frozenset[str]) -> str:
    scope: dict[str, str] = {"P": fl.arg} if fl.arg else {}
    arg: ArgT = ("v", "P") if fl.arg else None

    def action_eq() -> tuple[str, ActionM]:
        act = draw(st.sampled_from(actions))
        if act.arg is None:
            return f"A = {act.name}", act
        how = draw(st.sampled_from(["const", "any", *(["param"] * 2 if act.arg == fl.arg
                                                        else [])]))
        if how == "param":
            return f"A = {act.name}(P)", act
        if how == "any":
            return f"(exists Z9: {act.arg}. A = {act.name}(Z9))", act
        return f"A = {act.name}({draw(st.sampled_from(sig.sorts[act.arg]))})", act

    def cond() -> str:
        if draw(st.booleans()):
            return ""
        return " & " + _wrap(_formula(draw, sig, scope, 1), "S", rigid)

    if fl.value is None:
        head = _app(fl.name, arg, "do(A, S)")
        pos = [action_eq()[0] + cond() for _ in range(draw(st.integers(1, 2)))]
        neg = [action_eq()[0] + cond() for _ in range(draw(st.integers(0, 2)))]
        frame = _app(fl.name, arg, "S")
        for case in neg:
            frame += f" & ~({case})"
        body = " | ".join([f"({p})" for p in pos] + [frame])
        return f"{head} <-> {body}."
    # functional: f(P, do(A, S)) = Y <-> (A = t & Y = v) | ... | f(P, S) = Y & A != t ...
    head = _app(fl.name, arg, "do(A, S)") + " = Y"
    cur = _app(fl.name, arg, "S")
    top = max(int(v) for v in sig.sorts["lvl"])
    cases: list[str] = []
    changers: list[str] = []
    for _ in range(draw(st.integers(1, 2))):
        eq, act = action_eq()
        if act.arg == "lvl" and draw(st.booleans()):  # A = goto(Y): the value is the argument
            cases.append(f"(A = {act.name}(Y))")
            changers.append(f"(exists Z9: lvl. A = {act.name}(Z9))")
            continue
        values = [f"{cur} + 1", f"{cur} - 1", str(draw(st.integers(0, top)))]
        cases.append(f"({eq} & Y = {draw(st.sampled_from(values))})")
        changers.append(eq)
    frame = f"{cur} = Y" + "".join(f" & ~({c})" for c in changers)
    return f"{head} <-> {' | '.join(cases + [frame])}."


def _initial_relational(draw: Any, fl: FluentM, truth: dict[GroundAtom, bool]) -> list[str]:
    lines: list[str] = []
    if fl.arg is not None and draw(st.booleans()) and len(set(truth.values())) == 1:
        value = next(iter(truth.values()))
        lines.append(f"initially {'' if value else '~'}{fl.name}(X).")
        return lines
    parts: list[str] = []
    for atom, value in truth.items():
        text = _app(fl.name, ("c", atom[1][0]) if atom[1] else None, "")
        if value:
            if draw(st.integers(0, 3)) == 0:
                lines.append(f"{_app(fl.name, ('c', atom[1][0]) if atom[1] else None, 's0')}.")
            else:
                parts.append(text)
        elif draw(st.booleans()):
            parts.append(f"~{text}")
    if parts:
        lines.append(f"initially {' & '.join(parts)}.")
    return lines


def _initial_functional(draw: Any, fl: FluentM, vals: dict[GroundAtom, Value]) -> list[str]:
    if fl.arg is not None and len(set(vals.values())) == 1 and draw(st.booleans()):
        return [f"initially {fl.name}(X) = {next(iter(vals.values()))}."]
    lines: list[str] = []
    for atom, value in vals.items():
        arg: ArgT = ("c", atom[1][0]) if atom[1] else None
        if draw(st.booleans()):
            lines.append(f"initially {_app(fl.name, arg, '')} = {value}.")
        else:
            lines.append(f"{_app(fl.name, arg, 's0')} = {value}.")
    return lines


@st.composite
def chain_theories(draw: Any) -> GenTheory:
    """Theories whose plans need several steps: stage `i` is possible only after stage
    `i-1`, stages may consume earlier ones, a counter may have to reach its top, some
    stages are written as successor state axioms; distractor actions undo progress."""
    k = draw(st.integers(2, 4))
    lines = ["% generated by tests/strategies.py (chain)", "sort s1 = {c1, c2}."]
    top = draw(st.integers(0, 3))
    fluents = [FluentM(f"g{i}", None, None, draw(st.integers(0, 3)) == 0)
               for i in range(1, k + 1)]
    fluents.append(FluentM("h", "s1"))
    if top:
        lines.append(f"sort lvl = 0..{top}.")
        fluents.append(FluentM("n", None, "lvl"))
    actions = [ActionM(f"st{i}", None) for i in range(1, k + 1)]
    actions.append(ActionM("mark", "s1"))
    actions.append(ActionM("undo", None))
    if top:
        actions.append(ActionM("tick", None))
    for fl in fluents:
        lines.append(f"fluent {fl.name}{f'({fl.arg})' if fl.arg else ''}"
                     f"{f' : {fl.value}' if fl.value else ''}.")
    for act in actions:
        lines.append(f"action {act.name}{f'({act.arg})' if act.arg else ''}.")
    consumes = {i: draw(st.booleans()) for i in range(2, k + 1)}
    undone = draw(st.integers(1, k))
    for i in range(1, k + 1):
        need = [f"g{i - 1}"] if i > 1 else []
        if draw(st.integers(0, 3)) == 0:
            need.append("h(c1)" if draw(st.booleans()) else "exists X: s1. h(X)")
        if need:
            lines.append(f"poss(st{i}, S) <-> {' & '.join(need)}.")
    for i in range(1, k + 1):
        fl = fluents[i - 1]
        makers = [f"st{i}"]
        breakers = [f"st{j}" for j in range(i + 1, k + 1) if consumes.get(j) and j - 1 == i]
        if i == undone:
            breakers.append("undo")
        if fl.ssa:
            body = " | ".join([f"A = {m}" for m in makers]
                              + [f"g{i}(S)" + "".join(f" & A != {b}" for b in breakers)])
            lines.append(f"g{i}(do(A, S)) <-> {body}.")
        else:
            for m in makers:
                lines.append(f"{m} causes g{i}.")
            for b in breakers:
                cond = " if h(c2)" if b == "undo" and draw(st.booleans()) else ""
                lines.append(f"{b} causes ~g{i}{cond}.")
    lines.append("mark(X) causes h(X).")
    lines.append("undo causes ~h(Y).")
    if top:
        cond = draw(st.sampled_from(["", " if n < " + str(top), f" if g{k}"]))
        lines.append(f"tick causes n = n + 1{cond}.")
        lines.append("undo causes n = 0.")
        lines.append("initially n = 0.")
    goal = [f"g{k}"]
    if top and draw(st.booleans()):
        goal.append(f"n = {top}")
    if draw(st.booleans()):
        goal.append("h(c2)" if draw(st.booleans()) else "forall X: s1. h(X)")
    if k > 2 and draw(st.booleans()):
        goal.append("g1")
    if draw(st.integers(0, 2)) == 0:
        lines.append(f"always ~(g{k} & h(c1))" + ".")
    lines.append(f"goal {' & '.join(goal)}.")
    sorts: dict[str, tuple[Value, ...]] = {"s1": ("c1", "c2")}
    init_values: dict[GroundAtom, Value] = {}
    if top:
        sorts["lvl"] = tuple(range(top + 1))
        init_values[("n", ())] = 0
    return GenTheory("\n".join(lines) + "\n", sorts, tuple(fluents), tuple(actions),
                     init_values=init_values)


@st.composite
def action_sequences(draw: Any, gen: GenTheory, max_size: int = 4) -> tuple[str, ...]:
    return tuple(draw(st.lists(st.sampled_from(gen.ground_actions()), max_size=max_size)))


@st.composite
def holds_formulas(draw: Any, gen: GenTheory) -> Fml:
    """A closed formula over the theory's fluents, for projection queries."""
    obj_sorts = tuple(s for s in gen.sorts if s != "lvl")
    relational = tuple(f for f in gen.fluents if f.value is None)
    functional = tuple(f for f in gen.fluents if f.value is not None)
    rigids = tuple(sorted(gen.rigids.items()))
    sig = _Sig(gen.sorts, obj_sorts, relational, functional, rigids)
    return _formula(draw, sig, {}, 2)


def ground_atoms(gen: GenTheory) -> Iterator[GroundAtom]:
    for fl in gen.fluents:
        if fl.arg is None:
            yield (fl.name, ())
        else:
            for v in gen.sorts[fl.arg]:
                yield (fl.name, (v,))


__all__ = [
    "FluentM",
    "ActionM",
    "GenTheory",
    "action_sequences",
    "evaluate",
    "free_vars",
    "ground_atoms",
    "holds_formulas",
    "render",
    "sorted_vars",
    "chain_theories",
    "theories",
]

