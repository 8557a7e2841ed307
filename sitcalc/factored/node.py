"""A node's PartPlan sub-theory (FactoredPlan, docs/factored.md).

Node n's sub-theory is ground and propositional: its bag's fluents, its local ground
actions, its children's behaviours as abstract actions (segment j of behaviour b of child
c: `ab<c>_<b>_<j>`, with the child's phase `$ph` and behaviour `$bh` counters), and,
below the root, `env` actions that set the shared fluents to another valuation at most
`depth` times (`$envc`; never twice in a row, never last: `$last`). It is built as
explicit actions over keys (`NodeModel.acts`, for the explicit search) and as the checked
`Theory` of the same statements (`NodeModel.theory`, built as an AST, for clingo and the
reference interpreter).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from sitcalc.check import check
from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError, SolveError
from sitcalc.factored.env import env_conditions, valuations
from sitcalc.factored.formulas import (
    FALSE,
    GF,
    TRUE,
    GAtom,
    GEq,
    Key,
    g_and,
    g_atoms,
    g_not,
    g_or,
    g_subst,
    val_gf,
    value_term,
)
from sitcalc.factored.model import Effect as GroundEffect
from sitcalc.factored.options import Options
from sitcalc.factored.tree import Tree
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    ActionDecl,
    Always,
    And,
    App,
    Arith,
    Atom,
    Compare,
    Effect,
    EffectAxiom,
    FluentDecl,
    Formula,
    Goal,
    Initially,
    Int,
    Pos,
    PossAxiom,
    RangeLit,
    SetLit,
    Statement,
    Term,
    TheoryFile,
    Var,
)
from sitcalc.language.unparse import show_statement

__all__ = ["ENVC", "LAST", "Act", "Behaviour", "Context", "NodeModel", "NodeResult",
           "Segment", "expand", "node_model"]

ENVC: Key = ("$envc", ())  # a non-root node: how many env steps so far
LAST: Key = ("$last", ())  # a non-root node: the last step was an env step
COUNTERS = ("$ph", "$bh", "$envc")  # keys whose domain is a range 0..n


@dataclass
class Segment:
    pre: dict[Key, Any]
    post: dict[Key, Any]
    actions: tuple[str, ...]  # sub-theory action names
    trace: list[dict[Key, Any]]  # shared valuations visited, pre first, post last


@dataclass
class Behaviour:
    segments: list[Segment]
    guards: list[GF]  # pause 0..m: what the shared fluents must satisfy while waiting
    final: GF  # what the shared fluents must satisfy at the end of the whole plan


@dataclass
class NodeResult:
    behaviours: list[Behaviour]  # behaviour 0 may be the empty one (no segments)
    # sub-theory action name -> ("ground", text) | ("abs", c, b, j) | ("env", k)
    tokens: dict[str, tuple[Any, ...]]
    seconds: float
    rules: int
    atoms: int
    truncated: bool
    horizon: int


@frozen
class Act:
    """One action of a node's sub-theory, over keys: a local ground action, an abstract
    action (segment `seg` of a child whose shared atoms are `c_shared`) or an env action."""

    name: str
    poss: GF
    effects: tuple[GroundEffect, ...]
    c_shared: Sequence[Key] = ()
    seg: Segment | None = None
    cost: int = 1  # ground actions it stands for (env: 0, abstract: its segment's)


@dataclass
class Context:
    """What building a node's sub-theory reads: the tree, the results of the nodes solved
    so far, the value domains of the keys (grown by the counters of each node) and the
    prefix of the sub-theories' names (not a name of the theory)."""

    theory: Theory
    tree: Tree
    depth: int
    options: Options
    results: dict[int, NodeResult] = field(default_factory=dict)
    domains: dict[Key, tuple[Any, ...]] = field(default_factory=dict)
    order: dict[Key, int] = field(default_factory=dict)
    prefix: str = "zz"

    def __post_init__(self) -> None:
        taken = set(self.theory.constants) | {s.name for s in self.theory.symbols}
        while any(name.startswith(self.prefix) for name in taken):
            self.prefix += "q"
        self.order = {a: i for i, a in enumerate(self.tree.model.atoms)}
        self.domains = dict(self.tree.model.domains)

    def fname(self, key: Key) -> str:
        """The sub-theory fluent name of a key."""
        p = self.prefix
        if key[0] == "$ph":
            return f"{p}ph{key[1][0]}"
        if key[0] == "$bh":
            return f"{p}bh{key[1][0]}"
        if key == ENVC:
            return f"{p}envc"
        if key == LAST:
            return f"{p}last"
        return f"{p}f{self.order[key]}"

    def sorted_keys(self, keys: frozenset[Key]) -> list[Key]:
        return sorted(keys, key=lambda a: self.order[a])

    def setter(self, key: Key, value: Any) -> GroundEffect:
        """The effect that gives `key` the value `value`."""
        if key in self.domains:
            return (TRUE, key, "val", value)
        return (TRUE, key, "pos" if value else "neg", None)


def expand(ctx: Context, plan: Sequence[str], tokens: Mapping[str, tuple[Any, ...]]
           ) -> list[str]:
    """A node's plan as the ground actions it stands for (abstract actions expanded)."""
    out: list[str] = []
    for name in plan:
        tok = tokens[name]
        if tok[0] == "ground":
            out.append(tok[1])
        elif tok[0] == "abs":
            _, c, b, j = tok
            res = ctx.results[c]
            out += expand(ctx, res.behaviours[b].segments[j].actions, res.tokens)
        else:
            raise SolveError(f"internal error: env action {name} in an expanded plan")
    return out


@dataclass
class NodeModel:
    """Node n's sub-theory (module text)."""

    n: int
    tokens: dict[str, tuple[Any, ...]]
    constraints: list[GF]
    phi: GF  # the node's goal before the shared fluents are projected out
    shared: list[Key]
    keys: dict[str, Key]  # sub-theory fluent name -> key
    state_keys: list[Key]
    init: dict[Key, Any]
    acts: list[Act]
    goal: GF  # the sub-theory's goal (shared fluents projected out, no env step last)
    vals: list[dict[Key, Any]]  # the valuations of the shared fluents (env targets)
    statements: tuple[Statement, ...] = ()

    @property
    def file(self) -> str:
        return f"<factored node {self.n}>"

    def text(self) -> str:
        """The sub-theory as `.sc` text (for messages; the planner never parses it: the
        tests check that it parses to `statements`)."""
        lines = [f"% factored sub-theory of node {self.n}"]
        for stmt in self.statements:
            lines.append(show_statement(stmt) + ".")
        return "\n".join(lines) + "\n"

    def theory(self) -> Theory:
        """The checked sub-theory."""
        try:
            return check(TheoryFile(self.file, self.statements))
        except CpmpError as error:
            raise SolveError(f"internal error: the sub-theory of node {self.n} does not "
                             f"check: {error}\n{self.text()}") from None


# --------------------------------------------------------------------------- building


class _Builder:
    """Collects node n's sub-theory: state keys, initial values, constraints, goal parts,
    action tokens and actions."""

    def __init__(self, ctx: Context, n: int) -> None:
        tree = ctx.tree
        self.ctx, self.n = ctx, n
        self.bag = ctx.sorted_keys(tree.bags[n])
        self.shared = ctx.sorted_keys(tree.shared[n])
        self.is_root = tree.parent[n] is None
        self.state_keys: list[Key] = list(self.bag)
        self.init: dict[Key, Any] = {key: tree.model.init[key] for key in self.bag}
        self.constraints: list[GF] = list(tree.constraints[n])
        self.goal_parts: list[GF] = list(tree.goals[n])
        self.tokens: dict[str, tuple[Any, ...]] = {}
        self.acts: list[Act] = []
        self.not_last: tuple[GroundEffect, ...] = () if self.is_root else (
            (TRUE, LAST, "neg", None),)

    def child(self, c: int) -> None:
        """Child c's behaviours: its counters, its goal and pause guards, its segments as
        abstract actions."""
        ctx, res = self.ctx, self.ctx.results[c]
        ph, bh = ("$ph", (c,)), ("$bh", (c,))
        m = max((len(b.segments) for b in res.behaviours if b.segments), default=0)
        ctx.domains[ph] = tuple(range(m + 1))
        ctx.domains[bh] = tuple(range(len(res.behaviours) + 1))
        self.state_keys += [ph, bh]
        self.init[ph] = self.init[bh] = 0
        done: list[GF] = []
        for b, beh in enumerate(res.behaviours, start=1):
            mb = len(beh.segments)
            at_end = g_and([GEq(bh, b), GEq(ph, mb)]) if mb else GEq(ph, 0)
            done.append(at_end)
            self.goal_parts.append(g_or([g_not(at_end), beh.final]))
            for j, guard in enumerate(beh.guards):
                if guard != TRUE:
                    when = GEq(ph, 0) if j == 0 else g_and([GEq(bh, b), GEq(ph, j)])
                    self.constraints.append(g_or([g_not(when), guard]))
        self.goal_parts.append(g_or(done))
        c_shared = ctx.sorted_keys(ctx.tree.shared[c])
        for b, beh in enumerate(res.behaviours, start=1):
            for j, seg in enumerate(beh.segments, start=1):
                self.abstract(c, c_shared, b, j, seg, res)

    def abstract(self, c: int, c_shared: list[Key], b: int, j: int, seg: Segment,
                 res: NodeResult) -> None:
        ctx = self.ctx
        ph, bh = ("$ph", (c,)), ("$bh", (c,))
        name = f"{ctx.prefix}ab{c}_{b}_{j}"
        self.tokens[name] = ("abs", c, b - 1, j - 1)
        cond: list[GF] = [GEq(ph, j - 1), val_gf(seg.pre, ctx.domains)]
        if j > 1:
            cond.append(GEq(bh, b))
        effects: list[GroundEffect] = [(TRUE, ph, "val", j), (TRUE, bh, "val", b)]
        effects += [ctx.setter(k, seg.post[k]) for k in c_shared]
        cost = len(expand(ctx, seg.actions, res.tokens))
        self.acts.append(Act(name, g_and(cond), tuple(effects) + self.not_last, c_shared, seg,
                             cost))

    def transients(self) -> None:
        """The transient shared values of a child's segment (inside it, and inside its own
        children's segments, recursively) must satisfy this node's constraints -- its own
        and the pause guards of its other children -- with the rest of the bag as before the
        segment: the parent sees a segment as one step, the real plan passes through every
        one of these valuations."""
        for i, act in enumerate(self.acts):
            if act.seg is None:
                continue
            c_set = set(act.c_shared)
            relevant = g_and([g for g in self.constraints if g_atoms(g) & c_set])
            extra = [g_subst(relevant, v) for v in act.seg.trace[1:-1]]
            if extra:
                self.acts[i] = Act(act.name, g_and([act.poss, *extra]), act.effects,
                                   act.c_shared, act.seg, act.cost)

    def local(self) -> None:
        for a in self.ctx.tree.actions[self.n]:
            name = f"{self.ctx.prefix}a{len(self.tokens)}"
            self.tokens[name] = ("ground", a.name)
            self.acts.append(Act(name, a.poss, tuple(a.effects) + self.not_last))

    def env(self) -> list[dict[Key, Any]]:
        """The env actions (below the root): one per valuation of the shared fluents the
        rest of the theory can reach (`env.env_conditions`)."""
        ctx, tree = self.ctx, self.ctx.tree
        vals = valuations(self.shared, ctx.domains, tree.model.mutex,
                          ctx.options.valuation_limit)
        ctx.domains[ENVC] = tuple(range(ctx.depth + 1))
        self.state_keys += [ENVC, LAST]
        self.init[ENVC], self.init[LAST] = 0, False
        conds = env_conditions(tree, self.n, self.shared, vals, ctx.order, ctx.domains,
                               ctx.options.pauses)
        for k, val in enumerate(vals):
            if conds[k] == FALSE:
                continue
            name = f"{ctx.prefix}e{k}"
            self.tokens[name] = ("env", k)
            sets = [ctx.setter(a, v) for a, v in val.items()]
            poss = g_and([g_not(GAtom(LAST)), g_or([GEq(ENVC, e) for e in range(ctx.depth)]),
                          conds[k]])
            self.acts.append(Act(name, poss, ((TRUE, LAST, "pos", None),
                                              (TRUE, ENVC, "inc", None), *sets), cost=0))
        return vals


def node_model(ctx: Context, n: int) -> NodeModel:
    """Node n's sub-theory (module text); its children must be solved (`ctx.results`)."""
    bld = _Builder(ctx, n)
    for c in ctx.tree.children[n]:
        bld.child(c)
    if ctx.options.check_transients:
        bld.transients()
    bld.local()
    phi = g_and(bld.goal_parts)
    vals: list[dict[Key, Any]] = [] if bld.is_root else bld.env()
    if bld.is_root:
        goal = phi
    else:
        goal = g_and([g_not(GAtom(LAST)), g_or(g_subst(phi, v) for v in vals)])
    keys = {ctx.fname(key): key for key in bld.state_keys}
    nm = NodeModel(n, bld.tokens, bld.constraints, phi, bld.shared, keys, bld.state_keys,
                   bld.init, bld.acts, goal, vals)
    nm.statements = _Statements(ctx, nm).all()
    return nm


# --------------------------------------------------------------------------- as statements


class _Statements:
    """A node's sub-theory as the statements of a theory file (what the parser would read
    from its text; each statement placed on its own line of `<factored node n>`)."""

    def __init__(self, ctx: Context, nm: NodeModel) -> None:
        self.ctx, self.nm = ctx, nm
        self.out: list[Statement] = []

    def pos(self) -> Pos:
        return Pos(self.nm.file, len(self.out) + 2, 1)

    def term(self, key: Key) -> Term:
        return App(self.ctx.fname(key))

    def formula(self, g: GF) -> Formula:
        return g.to_formula(self.term)

    def all(self) -> tuple[Statement, ...]:
        nm = self.nm
        for key in nm.state_keys:
            self.out.append(self.declaration(key))
        for act in nm.acts:
            self.action(act)
        for g in nm.constraints:
            self.out.append(Always(self.formula(g), self.pos()))
        init = self.initially()
        if init:
            body = init[0] if len(init) == 1 else And(tuple(init))
            self.out.append(Initially(body, self.pos()))
        self.out.append(Goal(self.formula(nm.goal), self.pos()))
        return tuple(self.out)

    def declaration(self, key: Key) -> FluentDecl:
        name, domains = self.ctx.fname(key), self.ctx.domains
        if key not in domains:
            return FluentDecl(name, (), pos=self.pos())
        dom = domains[key]
        if key[0] in COUNTERS:
            return FluentDecl(name, (), RangeLit(0, dom[-1]), pos=self.pos())
        return FluentDecl(name, (), SetLit(tuple(value_term(v) for v in dom)), pos=self.pos())

    def action(self, act: Act) -> None:
        self.out.append(ActionDecl(act.name, (), self.pos()))
        self.out.append(PossAxiom(App(act.name), Var("S"), self.formula(act.poss), self.pos()))
        for cond, key, kind, value in act.effects:
            condition = None if cond == TRUE else self.formula(cond)
            self.out.append(EffectAxiom(App(act.name), (self.effect(key, kind, value),),
                                        condition, self.pos()))

    def effect(self, key: Key, kind: str, value: Any) -> Effect:
        fluent = App(self.ctx.fname(key))
        if kind == "pos":
            return Effect(fluent)
        if kind == "neg":
            return Effect(fluent, positive=False)
        if kind == "inc":
            return Effect(fluent, value=Arith("+", App(fluent.name), Int(1)))
        return Effect(fluent, value=value_term(value))

    def initially(self) -> list[Formula]:
        parts: list[Formula] = []
        for key in self.nm.state_keys:
            v = self.nm.init[key]
            if key in self.ctx.domains:
                parts.append(Compare("=", self.term(key), value_term(v)))
            elif v:
                parts.append(Atom(App(self.ctx.fname(key))))
        return parts
