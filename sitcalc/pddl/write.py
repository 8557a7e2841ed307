"""Writing the `.sc` theory of a prepared task: sorts, rigids, fluents, actions with their
`poss` and effect axioms, the initial situation, state invariants and goals, with the
optional symmetry breaking, no-op guards, relevance guards and reachable-instance guards of
the planning translation."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen
from sitcalc.pddl.invariants import find_invariants, group_positions, invariant_group_keys
from sitcalc.pddl.model import (
    TRUE,
    CondEffect,
    FAnd,
    FAtom,
    FEq,
    FFalse,
    FImply,
    FNot,
    FOr,
    FQuant,
    FTrue,
    atoms_of,
    conjuncts,
    variables,
)
from sitcalc.pddl.names import NameMap, Names, sc_name, var_name
from sitcalc.pddl.noops import noop_cases
from sitcalc.pddl.relevance import relevant_actions

if TYPE_CHECKING:
    from sitcalc.pddl.invariants import Invariant, Part
    from sitcalc.pddl.model import Formula, GAtom, Term
    from sitcalc.pddl.relaxed import Prepared
    from sitcalc.pddl.simplify import Action


@frozen
class Translation:
    """What `translate_full` returns: the `.sc` text, the name map back to PDDL, warnings,
    notes and the prepared task LM-cut reads."""

    text: str
    names: NameMap
    warnings: tuple[str, ...]
    static_predicates: tuple[str, ...]
    notes: tuple[str, ...]
    predicates: tuple[tuple[str, str], ...] = ()  # PDDL predicate -> its .sc fluent/rigid
    # the task read, simplified and relaxed-ground (with sort inference), for LM-cut
    prepared: Prepared | None = field(default=None, repr=False, compare=False)


# The most h^2 mutex pairs the translation writes (`Writer._mutex_lines`).
MAX_MUTEX_PAIRS = 10_000


class Writer:
    def __init__(self, prepared: Prepared, domain_file: str, problem_file: str,
                 invariants: bool = True, symmetry: bool = False,
                 noops: bool = False, relevance: bool = False,
                 reachable: bool = False) -> None:
        self.prepared = prepared  # its relaxed grounding is shared with LM-cut
        task, actions, goal = prepared.task, prepared.actions, prepared.goal
        static, notes = prepared.static_names, prepared.notes
        self.want_invariants = invariants
        self.want_symmetry = symmetry
        self.want_noops = noops  # leave out no-op instances (`noop_cases`)
        self.want_relevance = relevance  # leave out irrelevant instances (`relevant_actions`)
        # list the reachable instances where the lifted rules would be larger (`_reachable`)
        self.want_reachable = reachable
        self.reach_guards: dict[str, _Guard] = {}
        # action -> (its rigid, True if it lists the relevant instances); "" when none is
        self.relevance_guards: dict[str, tuple[str, bool]] = {}
        self.symmetry_clauses: dict[str, list[str]] = {}  # action -> poss conjuncts
        # action -> the parameters (index, objects) a symmetry clause is written for
        self.symmetry_plans: dict[str, list[tuple[int, frozenset[str]]]] = {}
        self.symmetric_pairs: list[tuple[str, str]] = []
        self.invariants: list[Invariant] = []
        self.task = task
        self.actions = actions
        self.goal = goal
        self.static = static
        self.notes = list(notes)
        self.domain_file = domain_file
        self.problem_file = problem_file
        self.names = Names()
        # usage sets per predicate position
        self.usage: dict[str, list[list[frozenset[str]]]] = {}
        self.read: set[str] = set()
        self.set_names: dict[frozenset[str], str] = {}
        self.sort_decls: list[tuple[str, str]] = []  # (name, expression), in order
        self.declared_sorts: set[str] = set()
        self.type_sort: dict[str, str] = {}
        self.context = "goal"

    # ----------------------------------------------------------------- usages

    def _term_set(self, term: Term, env: Mapping[str, frozenset[str]]) -> frozenset[str]:
        return frozenset((term[1],)) if term[0] == "c" else env[term[1]]

    def _use_atom(self, pred: str, args: tuple[Term, ...], env: Mapping[str, frozenset[str]]
                  ) -> None:
        slots = self.usage.setdefault(pred, [[] for _ in args])
        for i, a in enumerate(args):
            s = self._term_set(a, env)
            if s not in slots[i]:
                slots[i].append(s)

    def _use_formula(self, f: Formula, env: Mapping[str, frozenset[str]]) -> None:
        if isinstance(f, FAtom):
            self.read.add(f.pred)
            self._use_atom(f.pred, f.args, env)
        elif isinstance(f, FNot):
            self._use_formula(f.body, env)
        elif isinstance(f, FAnd | FOr):
            for p in f.parts:
                self._use_formula(p, env)
        elif isinstance(f, FImply):
            self._use_formula(f.left, env)
            self._use_formula(f.right, env)
        elif isinstance(f, FQuant):
            inner = dict(env)
            inner.update(f.vars)
            self._use_formula(f.body, inner)

    def collect_usage(self) -> None:
        for a in self.actions:
            env = dict(a.params)
            self._use_formula(a.pre, env)
            for eff in a.effects:
                inner = dict(env)
                inner.update(eff.vars)
                self._use_formula(eff.cond, inner)
        self._use_formula(self.goal, {})
        # written predicates that something reads: their effect literals count too
        for a in self.actions:
            env = dict(a.params)
            for eff in a.effects:
                inner = dict(env)
                inner.update(eff.vars)
                for lit in eff.literals:
                    if lit.pred in self.read:
                        self._use_atom(lit.pred, lit.args, inner)
        for a in self.actions:
            kept = []
            for eff in a.effects:
                lits = tuple(x for x in eff.literals if x.pred in self.read)
                if lits:
                    kept.append(CondEffect(eff.vars, eff.cond, lits))
            a.effects = kept
        mentioned: set[str] = set()
        for action in self.task.actions:
            mentioned |= {pred for pred, _ in atoms_of(action.pre)}
            for eff in action.effects:
                mentioned |= {pred for pred, _ in atoms_of(eff.cond)}
        mentioned |= {pred for pred, _ in atoms_of(self.task.goal)}
        for p in self.task.predicates:
            if p in self.read:
                continue
            if p in self.static and p in mentioned:
                self.notes.append(f"static predicate {p}: every use is decided by the "
                                  "parameter sorts or the initial state, so it is not declared")
            else:
                self.notes.append(f"predicate {p} is not declared: no precondition, effect "
                                  "condition or goal reads it")

    # ----------------------------------------------------------------- sorts

    def _assign_names(self) -> None:
        """Reserve names: predicates, actions, objects (in that order), and within each,
        first the PDDL names that are valid `.sc` names as they stand, so that a name that
        needs no change keeps it and a mapped name gives way on a clash."""
        entries = [("pred", p, "p_") for p in self.task.predicates if p in self.read]
        entries += [("act", a.name, "a_") for a in self.actions]
        entries += [("obj", o, "o_") for o in self.task.objects]
        for category, name, prefix in entries:
            if sc_name(name) == name and name[0].isalpha() and name not in self.names.taken:
                self.names.get(category, name, prefix)
        for category, name, prefix in entries:
            self.names.get(category, name, prefix)

    def obj(self, o: str) -> str:
        return self.names.get("obj", o, "o_")

    def _declare(self, name: str, expr: str) -> str:
        if name not in self.declared_sorts:
            self.declared_sorts.add(name)
            self.sort_decls.append((name, expr))
        return name

    def _set_literal(self, objs: frozenset[str]) -> str:
        order = {o: i for i, o in enumerate(self.task.objects)}
        return "{" + ", ".join(self.obj(o) for o in sorted(objs, key=order.__getitem__)) + "}"

    def _type_name(self, t: str) -> str:
        """Declare the sort of PDDL type `t` (and the subtypes it is made of)."""
        if t in self.type_sort:
            return self.type_sort[t]
        name = self.names.get("sort", t, "t_")
        self.type_sort[t] = name
        if t == "object":
            parts_types = [u for u in self.task.types
                           if not (self.task.type_parents.get(u, set()) - {"object"})]
            direct = frozenset(o for o, tags in self.task.object_types.items()
                               if tags == {"object"})
        else:
            parts_types = [u for u in self.task.types if t in self.task.type_parents.get(u, ())]
            direct = frozenset(o for o, tags in self.task.object_types.items() if t in tags)
        parts: list[str] = []
        covered: set[str] = set()
        for u in parts_types:
            objs = self.task.type_objects(u)
            if objs and not objs <= covered:
                parts.append(self._type_name(u))
                covered |= objs
        rest = direct - covered
        if rest or not parts:
            parts.append(self._set_literal(rest))
        self._declare(name, " + ".join(parts))
        return name

    def sort_of(self, objs: frozenset[str], hint: str) -> str:
        """The name of a sort holding exactly `objs` (declaring it when needed)."""
        if objs in self.set_names:
            return self.set_names[objs]
        for t in self.task.types + ["object"]:
            if (t == "object" or t in self.task.type_parents) \
                    and self.task.type_objects(t) == objs:
                name = self._type_name(t)
                self.set_names[objs] = name
                return name
        for p in self.task.predicates:
            if p in self.static and self.task.predicates[p].arity == 1:
                facts = frozenset(args[0] for name, args in self.task.init if name == p)
                if facts == objs:
                    name = self.names.get("guard", p + "_objs" if p in self.read else p, "t_",
                                          "sort")
                    self.set_names[objs] = name
                    return self._declare(name, self._set_literal(objs))
        # a hint already names another set (two swappable parameters of one action, two
        # maximal usages of one predicate): number it, or both sets would get one name
        base, number = hint, 2
        while ("fresh", hint) in self.names.by_key:
            hint = f"{base}{number}"
            number += 1
        name = self.names.get("fresh", hint, "t_", "sort")
        self.set_names[objs] = name
        return self._declare(name, self._set_literal(objs))

    def position_sort(self, pred: str, index: int) -> str:
        usages = self.usage[pred][index]
        union = frozenset().union(*usages)
        if union in self.set_names:
            return self.set_names[union]
        for t in self.task.types + ["object"]:
            if self.task.type_objects(t) == union:
                return self.sort_of(union, pred)
        maximal = [s for s in usages if not any(s < other for other in usages)]
        maximal = list(dict.fromkeys(maximal))
        singletons = frozenset().union(*(s for s in maximal if len(s) == 1 and s not in
                                         self.set_names))
        named = [s for s in maximal if s in self.set_names or len(s) > 1]
        parts = [self.set_names[s] if s in self.set_names else self.sort_of(s, f"{pred}_set")
                 for s in named]
        rest = singletons - frozenset().union(*named) if named else singletons
        if rest:
            parts.append(self._set_literal(rest))
        if len(parts) == 1 and not rest:
            return parts[0]
        name = self.names.get("fresh", f"{pred}_arg{index + 1}", "t_", "sort")
        self.set_names[union] = name
        return self._declare(name, " + ".join(parts))

    # ----------------------------------------------------------------- formulas

    def term(self, t: Term, vmap: Mapping[str, str]) -> str:
        return vmap[t[1]] if t[0] == "?" else self.obj(t[1])

    def atom(self, pred: str, args: tuple[Term, ...], vmap: Mapping[str, str]) -> str:
        name = self.names.get("pred", pred, "p_")
        if not args:
            return name
        return f"{name}(" + ", ".join(self.term(a, vmap) for a in args) + ")"

    # precedence: 0 <->, 1 ->, 2 |, 3 &, 4 ~ and atoms
    def formula(self, f: Formula, vmap: dict[str, str], taken: set[str], ctx: int = 0,
                guard: tuple[_Guard, str] | None = None, positive: bool = True) -> str:
        """The `.sc` text of `f`. With `guard` (an action's reachable-instance guard and its
        atom in `vmap`'s names), a quantifier the compiler makes an auxiliary predicate of
        (`forall`, or `exists` under a negation) gets the guard inside where its parameters
        range over more than the listed instances: `forall V. G -> f`, `exists V. G & f`
        (the same formula where G holds, as it does wherever the action is possible)."""
        if isinstance(f, FTrue):
            return "true"
        if isinstance(f, FFalse):
            return "false"
        if isinstance(f, FAtom):
            return self.atom(f.pred, f.args, vmap)
        if isinstance(f, FEq):
            return f"{self.term(f.left, vmap)} = {self.term(f.right, vmap)}"
        if isinstance(f, FNot):
            if isinstance(f.body, FEq):
                return f"{self.term(f.body.left, vmap)} != {self.term(f.body.right, vmap)}"
            return "~" + self.formula(f.body, vmap, taken, 4, guard, not positive)
        if isinstance(f, FAnd):
            text = " & ".join(self.formula(p, vmap, taken, 4, guard, positive)
                              for p in f.parts)
            return f"({text})" if ctx > 3 else text
        if isinstance(f, FOr):
            text = " | ".join(self.formula(p, vmap, taken, 3, guard, positive)
                              for p in f.parts)
            return f"({text})" if ctx > 2 else text
        if isinstance(f, FImply):
            text = (self.formula(f.left, vmap, taken, 2, guard, not positive) + " -> "
                    + self.formula(f.right, vmap, taken, 2, guard, positive))
            return f"({text})" if ctx > 1 else text
        if isinstance(f, FQuant):
            inner = dict(vmap)
            decls = []
            for v, objs in f.vars:
                name = var_name(v, taken)
                inner[v] = name
                decls.append(f"{name}: {self.sort_of(objs, f'{self.context}_{v}')}")
            universal = (f.kind == "forall") == positive  # an auxiliary predicate
            if guard is not None and universal and guard[0].needed(variables(f)):
                glue = " -> " if f.kind == "forall" else " & "
                body = guard[1] + glue + self.formula(f.body, inner, taken,
                                                      2 if f.kind == "forall" else 4,
                                                      guard, positive)
            else:
                body = self.formula(f.body, inner, taken, 0, guard, positive)
            text = f"{f.kind} {', '.join(decls)}. " + body
            return f"({text})" if ctx > 0 else text
        raise AssertionError(f)

    # ----------------------------------------------------------------- the theory

    def write(self) -> tuple[str, NameMap]:
        self.collect_usage()
        self._assign_names()
        task = self.task
        # resolve every sort before writing anything (declarations come first in the text)
        action_sorts, read_preds, pred_sorts = self._resolve_sorts()
        # quantifier and effect-variable sorts are declared while writing the axioms: write
        # them into a buffer first
        symmetry_decls = self._symmetry(pred_sorts) if self.want_symmetry else []
        useful = relevant_actions(self.prepared) if self.want_relevance else None
        reach_decls = self._reachable(action_sorts, useful) if self.want_reachable else []
        relevance_decls = self._relevance(action_sorts, useful) if self.want_relevance else []
        self._symmetry_texts(pred_sorts)
        body: list[str] = []
        for a in self.actions:
            body.extend(self._action_text(a, pred_sorts))
        self.context = "goal"
        goal_taken = {"S"}
        goal_lines = [f"goal {self.formula(c, {}, goal_taken)}."
                      for c in (conjuncts(self.goal) or [TRUE])]

        names = NameMap(
            tuple((self.names.get("act", a.name, "a_"), a.name) for a in self.actions),
            tuple((self.obj(o), o) for o in task.objects if self.obj(o) != o),
        )
        out = self._header(names)
        static_read = [p for p in read_preds if p in self.static]
        static_lines: list[str] = []
        for p in static_read:
            static_lines.append(self._decl("rigid", p, pred_sorts[p]))
            facts = self._facts(p, pred_sorts[p])
            for chunk in _chunks(facts, 6):
                static_lines.append("  ".join(f"{x}." for x in chunk))
        _section(out, ["% ---- static predicates (no action changes them)"], static_lines)
        _section(out, ["% ---- interchangeable objects (swapping two changes no static fact "
                       "and not the goal)"], symmetry_decls)
        _section(out, ["% ---- the action instances that can help reach the goal: they add an "
                       "atom the goal or the",
                       "% precondition of such an instance reads (listed as useful_A, or the "
                       "others as useless_A);",
                       "% the others are left out, since no shortest plan has one"],
                 relevance_decls)
        _section(out, ["% ---- the instances of an action that relaxed reachability allows "
                       "(and that can help reach",
                       "% the goal), listed where the rules over its parameters' sorts would "
                       "be larger than the list:",
                       "% no other instance is possible in a reachable state"], reach_decls)
        fluents = [p for p in read_preds if p not in self.static]
        _section(out, ["% ---- fluents"],
                 [self._decl("fluent", p, pred_sorts[p]) for p in fluents])
        out.append("% ---- actions")
        for a in self.actions:
            out.append(self._decl("action", a.name, action_sorts[a.name], "act"))
        out.append("")
        out.extend(body)
        out.append("% ---- initial situation (closed world: every other fluent is false)")
        for p in fluents:
            facts = self._facts(p, pred_sorts[p])
            if facts:
                out.append("initially " + " & ".join(facts) + ".")
        out.append("")
        _section(out, ["% ---- state invariants: true in every reachable state (checked by "
                       "induction over the",
                       "% actions), so they change no plan; they let the solver refute short "
                       "horizons early"], self._invariant_lines())
        out.append("% ---- goal")
        out.extend(goal_lines)
        return "\n".join(out) + "\n", names

    def _resolve_sorts(self) -> tuple[dict[str, list[str]], list[str], dict[str, list[str]]]:
        """The sorts of each action's parameters, the predicates read and the sorts of their
        argument positions."""
        task = self.task
        action_sorts: dict[str, list[str]] = {}
        for a in self.actions:
            declared = []
            for p, objs in a.params:
                declared.append(self.sort_of(objs, f"{a.name}_{p}"))
            action_sorts[a.name] = declared
        read_preds = [p for p in task.predicates if p in self.read]
        pred_sorts: dict[str, list[str]] = {}
        for p in read_preds:
            pred_sorts[p] = [self.position_sort(p, i) for i in range(task.predicates[p].arity)]
        return action_sorts, read_preds, pred_sorts

    def _header(self, names: NameMap) -> list[str]:
        """The text's first lines: where it comes from, the name map, the notes, the sorts."""
        task = self.task
        out: list[str] = []
        out.append(f"% Translated by cpmp from {Path(self.domain_file).name} "
                   f"(domain {task.domain_name}) and {Path(self.problem_file).name} "
                   f"(problem {task.problem_name}).")
        out.append("% PDDL names of the actions and objects whose .sc name differs "
                   "(for IPC plans):")
        out.extend(names.header_lines())
        for note in self.notes:
            out.append(f"% {note}")
        out.append("")
        out.append("% ---- sorts (PDDL types, and the objects a parameter can take)")
        for name, expr in self.sort_decls:
            out.append(f"sort {name} = {expr}.")
        out.append("")
        return out

    # ----------------------------------------------------------------- symmetry

    def _swap_formula(self, f: Formula, a: str, b: str) -> Formula:
        def term(t: Term) -> Term:
            if t[0] == "c" and t[1] in (a, b):
                return ("c", b if t[1] == a else a)
            return t

        if isinstance(f, FAtom):
            return FAtom(f.pred, tuple(term(x) for x in f.args))
        if isinstance(f, FEq):
            return FEq(term(f.left), term(f.right))
        if isinstance(f, FNot):
            return FNot(self._swap_formula(f.body, a, b))
        if isinstance(f, FAnd):
            return FAnd(tuple(self._swap_formula(x, a, b) for x in f.parts))
        if isinstance(f, FOr):
            return FOr(tuple(self._swap_formula(x, a, b) for x in f.parts))
        if isinstance(f, FImply):
            return FImply(self._swap_formula(f.left, a, b), self._swap_formula(f.right, a, b))
        if isinstance(f, FQuant):
            return FQuant(f.kind, f.vars, self._swap_formula(f.body, a, b))
        return f

    def _symmetric_pairs(self, limit: int = 2000) -> list[tuple[str, str]]:
        """Pairs (o, o') of objects, o first in the problem's order, that the task cannot tell
        apart except by the initial state: same types, not domain constants, swapping them
        maps the static facts and the goal onto themselves."""
        task = self.task
        static_facts = {p: frozenset(args for name, args in task.init if name == p)
                        for p in self.static}
        mentions: dict[str, list[tuple[str, tuple[str, ...]]]] = {}
        for p, facts in static_facts.items():
            for args in facts:
                for o in set(args):
                    mentions.setdefault(o, []).append((p, args))
        goal_parts = frozenset(conjuncts(self.goal))
        groups: dict[frozenset[str], list[str]] = {}
        for o in task.objects:
            if o not in task.constants:
                groups.setdefault(frozenset(task.object_types[o]), []).append(o)
        pairs: list[tuple[str, str]] = []
        for members in groups.values():
            for i, a in enumerate(members):
                for b in members[i + 1:]:
                    swap = {a: b, b: a}
                    ok = True
                    for p, args in mentions.get(a, []) + mentions.get(b, []):
                        if tuple(swap.get(x, x) for x in args) not in static_facts[p]:
                            ok = False
                            break
                    if ok and frozenset(conjuncts(self._swap_formula(self.goal, a, b))) \
                            != goal_parts:
                        ok = False
                    if ok:
                        pairs.append((a, b))
                        if len(pairs) > limit:
                            return []
        return pairs

    def _symmetry(self, pred_sorts: Mapping[str, list[str]]) -> list[str]:
        """Declarations for symmetry breaking; fills `symmetry_clauses` (poss conjuncts)."""
        pairs = self._symmetric_pairs()
        if not pairs:
            return []
        paired = {o for pair in pairs for o in pair}
        fluents = [p for p in self.task.predicates if p in self.read and p not in self.static]
        members = {p: [self._sort_members(s) for s in pred_sorts[p]] for p in fluents}
        plans: list[tuple[Action, int, frozenset[str]]] = []
        for a in self.actions:
            for i, (_p, dom) in enumerate(a.params):
                cls = dom & paired
                if not any(x in dom and y in dom for x, y in pairs):
                    continue
                # every fluent position the clause mentions must hold the whole parameter
                # range, or the .sc reading (a variable ranges over the intersection of the
                # positions it fills) would narrow the action
                if all(not (m & cls) or dom <= m for p in fluents for m in members[p]):
                    plans.append((a, i, dom))
        if not plans:
            return []
        self.symmetric_pairs = pairs
        sw_objs = frozenset().union(*(dom for _a, _i, dom in plans))
        sw_sort = self.sort_of(sw_objs, "swappable_objects")
        rigid = self.names.get("symmetry", "swappable", "p_", "pred")
        for a, i, dom in plans:
            self.symmetry_plans.setdefault(a.name, []).append((i, dom))
        facts = [f"{rigid}({self.obj(x)}, {self.obj(y)})." for x, y in pairs
                 if x in sw_objs and y in sw_objs]
        lines = [f"rigid {rigid}({sw_sort}, {sw_sort})."]
        lines += ["  ".join(chunk) for chunk in _chunks(facts, 6)]
        return lines

    def _symmetry_texts(self, pred_sorts: Mapping[str, list[str]]) -> None:
        """The symmetry clauses of `symmetry_plans` (after `_reachable`, whose guards they
        take where their rules would be larger than the action's list)."""
        if not self.symmetry_plans:
            return
        paired = {o for pair in self.symmetric_pairs for o in pair}
        fluents = [p for p in self.task.predicates if p in self.read and p not in self.static]
        members = {p: [self._sort_members(s) for s in pred_sorts[p]] for p in fluents}
        rigid = self.names.get("symmetry", "swappable", "p_", "pred")
        for a in self.actions:
            for i, dom in self.symmetry_plans.get(a.name, []):
                self.symmetry_clauses.setdefault(a.name, []).append(
                    self._symmetry_clause(a, i, dom, rigid, fluents, members, paired,
                                          self.reach_guards.get(a.name)))

    def _symmetry_params(self, a: Action, index: int, dom: frozenset[str]) -> list[int]:
        """The parameters a symmetry clause mentions: the one it is for, and the earlier ones
        that can take an interchangeable object (`O != Y`)."""
        paired = {o for pair in self.symmetric_pairs for o in pair}
        cls = dom & frozenset(paired)
        return [j for j in range(index) if a.params[j][1] & cls] + [index]

    # ----------------------------------------------------------------- reachable instances

    def _aux_params(self, a: Action) -> Iterator[set[str]]:
        """For each auxiliary predicate the compiler makes of the action's `poss` and effect
        axioms (a universal quantifier, or a negated existential one: the compiler collects
        their counterexamples), the action parameters it ranges over."""
        params = {p for p, _ in a.params}
        yield from _aux_nodes(a.pre, params, True)
        for eff in a.effects:
            yield from _aux_nodes(eff.cond, params, True)
        for i, dom in self.symmetry_plans.get(a.name, []):
            yield {a.params[j][0] for j in self._symmetry_params(a, i, dom)}

    def _reachable(self, action_sorts: Mapping[str, list[str]],
                   useful: AbstractSet[tuple[str, tuple[str, ...]]] | None) -> list[str]:
        """Declarations of the reachable-instance guards; fills `reach_guards`.

        The compiler turns a universal quantifier (or a negated existential) of a `poss` or
        effect axiom into an auxiliary predicate over the action parameters it mentions,
        each ranging over its whole sort: with many parameters (a symmetry clause over the
        earlier ones, an ADL `forall`) that is the product of their sorts, at every step,
        where relaxed reachability has already found the few instances that can ever occur.
        For an action where such a product exceeds the number of those instances, the
        instances are listed (those of the relaxed grounding no h^2 mutex pair rules out,
        and with `useful`, only those that can help reach the goal) as a rigid, which is
        the first conjunct of its `poss` and is repeated inside each such quantifier, so
        that every rule about the action is ground only for its listed instances. No other
        instance is possible in a reachable state (and with `useful`, no shortest plan has
        one), so no plan that matters is lost."""
        ground = self.prepared.ground
        if ground is None:  # too big to ground: the lifted rules it is
            return []
        instances: dict[str, list[tuple[str, ...]]] = {}
        for g in ground:
            if useful is None or g.name in useful:
                instances.setdefault(g.name[0], []).append(g.name[1])
        lines: list[str] = []
        for a in self.actions:
            sizes = {p: len(objs) for p, objs in a.params}
            found = instances.get(a.name, [])
            lifted = max((math.prod(sizes[p] for p in group)
                          for group in self._aux_params(a)), default=0)
            if lifted <= len(found):
                continue
            if not found:
                self.reach_guards[a.name] = _Guard("", 0, sizes)
                continue
            rigid = self.names.get("reachable", f"reachable_{a.name}", "p_", "pred")
            lines.append(f"rigid {rigid}({', '.join(action_sorts[a.name])}).")
            facts = [f"{rigid}({', '.join(self.obj(x) for x in args)})." for args in found]
            lines += ["  ".join(chunk) for chunk in _chunks(facts, 6)]
            self.reach_guards[a.name] = _Guard(rigid, len(found), sizes)
        return lines

    # ----------------------------------------------------------------- relevance

    def _relevance(self, action_sorts: Mapping[str, list[str]],
                   useful: AbstractSet[tuple[str, tuple[str, ...]]] | None) -> list[str]:
        """Declarations for the relevance guards; fills `relevance_guards`: per action with
        irrelevant instances, a rigid that lists its relevant instances (positive) or, when
        fewer, its irrelevant ones, or no rigid ("") when no instance is relevant. An action
        with a reachable-instance guard needs none: that list holds only relevant ones."""
        ground = self.prepared.relaxed  # with the instances no reachable state allows, which
        if useful is None or ground is None:  # are not useful: they are left out too
            return []
        instances: dict[str, list[tuple[str, ...]]] = {}
        for g in ground:
            instances.setdefault(g.name[0], []).append(g.name[1])
        lines: list[str] = []
        for a in self.actions:
            if a.name in self.reach_guards:
                continue
            found = instances.get(a.name, [])
            keep = [args for args in found if (a.name, args) in useful]
            drop = [args for args in found if (a.name, args) not in useful]
            if not drop:
                continue
            if not keep:
                self.relevance_guards[a.name] = ("", True)
                continue
            positive = len(keep) <= len(drop)
            word = "useful" if positive else "useless"
            rigid = self.names.get("relevance", f"{word}_{a.name}", "p_", "pred")
            lines.append(f"rigid {rigid}({', '.join(action_sorts[a.name])}).")
            facts = [f"{rigid}({', '.join(self.obj(x) for x in args)})."
                     for args in (keep if positive else drop)]
            lines += ["  ".join(chunk) for chunk in _chunks(facts, 6)]
            self.relevance_guards[a.name] = (rigid, positive)
        return lines

    def _symmetry_clause(self, a: Action, index: int, dom: frozenset[str], rigid: str,
                         fluents: Sequence[str], members: Mapping[str, list[frozenset[str]]],
                         paired: frozenset[str] | set[str], guard: _Guard | None = None
                         ) -> str:
        taken = {"S"}
        vmap = {p: var_name(p, taken) for p, _ in a.params}
        x = vmap[a.params[index][0]]
        o = var_name("o", taken)
        cls = dom & frozenset(paired)
        conds = [f"{rigid}({o}, {x})"]
        mentioned = {a.params[j][0] for j in self._symmetry_params(a, index, dom)}
        if guard is not None and guard.rigid and guard.needed(mentioned):
            conds.insert(0, guard.atom(a, vmap))
        for j in range(index):
            if a.params[j][1] & cls:
                conds.append(f"{o} != {vmap[a.params[j][0]]}")
        for p in fluents:
            q = [k for k, m in enumerate(members[p]) if m & cls]
            if not q:
                continue
            for labels in _swap_patterns(len(q)):
                conds.append(self._swap_condition(p, members[p], q, labels, o, x, taken))
        return f"~(exists {o}: {self.sort_of(cls, f'{a.name}_swappable')}. {' & '.join(conds)})"

    def _swap_condition(self, p: str, members: list[frozenset[str]], q: list[int],
                        labels: tuple[str, ...], o: str, x: str, taken: set[str]) -> str:
        """Swapping `o` and `x` at the positions `q` of fluent `p` labelled O or X (the
        others range over their sort, different from both where in `q`) leaves `p`
        unchanged."""
        names: list[str] = []
        decls: list[str] = []
        guards: list[str] = []
        left: list[str] = []
        right: list[str] = []
        for k in range(len(members)):
            if k in q and labels[q.index(k)] != "_":
                lab = labels[q.index(k)]
                left.append(o if lab == "O" else x)
                right.append(x if lab == "O" else o)
                continue
            v = var_name("v", taken)
            names.append(v)
            decls.append(f"{v}: {self.sort_of(members[k], f'{p}_arg{k + 1}')}")
            if k in q:
                guards += [f"{v} != {o}", f"{v} != {x}"]
            left.append(v)
            right.append(v)
        pred = self.names.get("pred", p, "p_")
        body = f"({pred}({', '.join(left)}) <-> {pred}({', '.join(right)}))"
        if guards:
            body = f"({' & '.join(guards)} -> {body})"
        if decls:
            body = f"(forall {', '.join(decls)}. {body})"
        return body

    def _invariant_lines(self) -> list[str]:
        if not self.want_invariants:
            return []
        fluents = {p: self.task.predicates[p].arity for p in self.task.predicates
                   if p in self.read and p not in self.static}
        ground = self.prepared.ground
        if ground is not None:  # None: too big to ground
            self.invariants = find_invariants(ground, self.task.init, fluents)
        lines: list[str] = []
        seen: set[str] = set()
        for inv in self.invariants:
            k = len(inv[0].params)
            params = ["X", "Y", "Z", "W"][:k] if k <= 4 else [f"X{i + 1}" for i in range(k)]

            def atom(part: Part, counted: str, params: list[str] = params) -> str:
                args: list[Term] = [("?", "")] * self.task.predicates[part.pred].arity
                for value, position in zip(params, part.params, strict=True):
                    args[position] = ("?", value)
                if part.counted is not None:
                    args[part.counted] = ("?", counted)
                return self.atom(part.pred, tuple(args), {v: v for v in params + ["C", "D"]})

            for i, first in enumerate(inv):
                for second in inv[i:]:
                    if first is second:
                        if first.counted is None:
                            continue
                        text = f"always {atom(first, 'C')} & {atom(first, 'D')} -> C = D."
                    elif any(not self._position_objects(first.pred, a)
                             & self._position_objects(second.pred, b)
                             for a, b in zip(first.params, second.params, strict=True)):
                        # no object fills both positions (driverlog: driving(X, C) of a
                        # driver and in(X, D) of a package): the pair says nothing
                        continue
                    else:
                        text = f"always ~({atom(first, 'C')} & {atom(second, 'D')})."
                    if text not in seen:
                        seen.add(text)
                        lines.append(text)
        lines += self._mutex_lines(self.prepared.mutexes, fluents)
        return lines

    def _mutex_lines(self, pairs: Sequence[tuple[GAtom, GAtom]],
                     fluents: Mapping[str, int]) -> list[str]:
        """The h^2 mutex pairs (`mutexes.h2_mutexes`) of fluents that no invariant above
        already makes exclusive, as a rigid of the pairs for each two predicates and an
        `always` that no listed pair holds together; none when there are more than
        `MAX_MUTEX_PAIRS` (each is a constraint at every step)."""
        if not pairs:
            return []
        groups: dict[GAtom, set[tuple[int, tuple[str, ...]]]] = {}
        positions = [group_positions(inv) for inv in self.invariants]

        def group_keys(atom: GAtom) -> set[tuple[int, tuple[str, ...]]]:
            if atom not in groups:
                groups[atom] = {(k, key) for k, pos in enumerate(positions)
                                for key in invariant_group_keys(pos, atom)}
            return groups[atom]

        objects: dict[tuple[str, int], frozenset[str]] = {}  # of each fluent position

        def fits(atom: GAtom) -> bool:
            pred, args = atom
            if pred not in fluents:
                return False
            for i, a in enumerate(args):
                if (pred, i) not in objects:
                    objects[pred, i] = self._position_objects(pred, i)
                if a not in objects[pred, i]:
                    return False
            return True

        by_preds: dict[tuple[str, str], list[tuple[GAtom, GAtom]]] = {}
        for p, q in pairs:
            if fits(p) and fits(q) and not group_keys(p) & group_keys(q):
                by_preds.setdefault((p[0], q[0]), []).append((p, q))
        total = sum(len(found) for found in by_preds.values())
        if not total:
            return []
        if total > MAX_MUTEX_PAIRS:
            return [f"% {total} pairs of atoms are never true together (h^2 reachability) "
                    f"beyond the invariants above: more than {MAX_MUTEX_PAIRS}, so none is "
                    "written"]
        lines = ["% pairs of atoms never true together in a reachable state (h^2 "
                 "reachability), beyond the invariants above"]
        for (first, second), found in by_preds.items():
            xs = [f"X{i + 1}" for i in range(fluents[first])]
            ys = [f"Y{i + 1}" for i in range(fluents[second])]
            p_atom = self.atom(first, tuple(("?", v) for v in xs), {v: v for v in xs})
            q_atom = self.atom(second, tuple(("?", v) for v in ys), {v: v for v in ys})
            if not xs and not ys:
                lines.append(f"always ~({p_atom} & {q_atom}).")
                continue
            rigid = self.names.get("mutex", f"mutex_{first}_{second}", "p_", "pred")
            sorts = [self.position_sort(first, i) for i in range(len(xs))]
            sorts += [self.position_sort(second, i) for i in range(len(ys))]
            lines.append(f"rigid {rigid}({', '.join(sorts)}).")
            facts = [f"{rigid}({', '.join(self.obj(a) for a in p[1] + q[1])})."
                     for p, q in found]
            lines += ["  ".join(chunk) for chunk in _chunks(facts, 4)]
            lines.append(f"always ~({rigid}({', '.join(xs + ys)}) & {p_atom} & {q_atom}).")
        return lines

    def _position_objects(self, pred: str, index: int) -> frozenset[str]:
        """The objects argument `index` of fluent `pred` ranges over in the translation."""
        return self._sort_members(self.position_sort(pred, index))

    def _decl(self, keyword: str, pred: str, sorts: Sequence[str], category: str = "pred"
              ) -> str:
        name = self.names.get(category, pred, "p_" if category == "pred" else "a_")
        return f"{keyword} {name}({', '.join(sorts)})." if sorts else f"{keyword} {name}."

    def _facts(self, pred: str, sorts: Sequence[str]) -> list[str]:
        members = [self._sort_members(s) for s in sorts]
        order = {o: i for i, o in enumerate(self.task.objects)}
        rows = sorted((args for name, args in self.task.init if name == pred),
                      key=lambda args: [order[a] for a in args])
        out = []
        for args in rows:
            if all(a in m for a, m in zip(args, members, strict=True)):
                out.append(self.atom(pred, tuple(("c", a) for a in args), {}))
        return out

    def _sort_members(self, name: str) -> frozenset[str]:
        for objs, n in self.set_names.items():
            if n == name:
                return objs
        for t, n in self.type_sort.items():
            if n == name:
                return self.task.type_objects(t)
        raise AssertionError(name)

    def _action_text(self, a: Action, pred_sorts: Mapping[str, list[str]]) -> list[str]:
        self.context = a.name
        out = [f"% {a.name}"]
        taken = {"S"}
        vmap = {p: var_name(p, taken) for p, _ in a.params}
        name = self.names.get("act", a.name, "a_")
        head = f"{name}({', '.join(vmap[p] for p, _ in a.params)})" if a.params else name
        inside = self._poss_text(a, head, vmap, taken, out)
        env = dict(a.params)
        for eff in a.effects:
            out.append(self._effect_text(a, eff, head, vmap, taken, env, pred_sorts, inside))
        out.append("")
        return out

    def _poss_text(self, a: Action, head: str, vmap: dict[str, str], taken: set[str],
                   out: list[str]) -> tuple[_Guard, str] | None:
        """Append the comments and the precondition axiom of `a` to `out`; the
        reachable-instance guard the precondition's formula sits inside (or None)."""
        clauses = self.symmetry_clauses.get(a.name, [])
        cases = noop_cases(a.params, a.pre, a.effects) if self.want_noops else []
        guards = self._noop_guards(cases, vmap)
        first, inside = self._reach_guard(a, vmap, out)
        relevance = self._relevance_guard(a, vmap, out)
        if relevance is not None:
            guards.append(relevance)
        if cases:
            where = " or ".join(" & ".join(f"{self.term(x, vmap)} = {self.term(y, vmap)}"
                                           for x, y in case) for case in cases)
            out.append(f"% no-op instances left out: {'always' if not where else 'with ' + where}"
                       " it changes nothing, and")
            out.append("% no shortest plan has a step that changes nothing")
        if clauses:
            out.append("% symmetry breaking: in a state that swapping two interchangeable "
                       "objects O < X leaves")
            out.append("% unchanged, only the action with O (not X) at the first place either "
                       "occurs is kept")
        if clauses or guards or first:
            parts = [] if isinstance(a.pre, FTrue) else [
                self.formula(a.pre, dict(vmap), set(taken), 3, inside)]
            out.append(f"poss({head}, S) <-> {' & '.join(first + parts + guards + clauses)}.")
        elif not isinstance(a.pre, FTrue):
            out.append(f"poss({head}, S) <-> {self.formula(a.pre, dict(vmap), set(taken))}.")
        return inside

    def _reach_guard(self, a: Action, vmap: dict[str, str], out: list[str]
                     ) -> tuple[list[str], tuple[_Guard, str] | None]:
        """The reachable-instance guard of `a` as the precondition's first conjuncts and the
        guard its formula sits inside; its comment appended to `out`."""
        reach = self.reach_guards.get(a.name)
        if reach is None:
            return [], None
        first = [reach.atom(a, vmap)] if reach.rigid else ["false"]
        inside = (reach, first[0]) if reach.rigid else None
        out.append("% only the instances in " + (reach.rigid or "no list") + " (above): "
                   + ("the rules over its parameters' sorts would be larger"
                      if reach.rigid else "relaxed reachability allows none that matters"))
        return first, inside

    def _relevance_guard(self, a: Action, vmap: dict[str, str], out: list[str]) -> str | None:
        """The relevance guard of `a` (None: all its instances may help); its comment
        appended to `out`."""
        relevance = self.relevance_guards.get(a.name)
        if relevance is None:
            return None
        rigid, positive = relevance
        args = ", ".join(vmap[p] for p, _ in a.params)
        out.append("% only the instances that can help reach the goal: "
                   + ("none" if not rigid else
                      f"those {'in' if positive else 'not in'} {rigid}"))
        return "false" if not rigid else f"{'' if positive else '~'}{rigid}({args})"

    def _effect_text(self, a: Action, eff: CondEffect, head: str, vmap: dict[str, str],
                     taken: set[str], env: dict[str, frozenset[str]],
                     pred_sorts: Mapping[str, list[str]],
                     inside: tuple[_Guard, str] | None) -> str:
        """One (conditional) effect of `a` as a `causes` statement."""
        etaken = set(taken)
        emap = dict(vmap)
        inner = dict(env)
        inner.update(eff.vars)
        lit_vars = {x[1] for lit in eff.literals for x in lit.args if x[0] == "?"}
        free = [(v, objs) for v, objs in eff.vars if v in lit_vars]
        only_cond = tuple((v, objs) for v, objs in eff.vars if v not in lit_vars)
        cond = eff.cond
        if only_cond:
            cond = FQuant("exists", only_cond, cond)
        for v, _objs in free:
            emap[v] = var_name(v, etaken)
        guards: list[str] = []
        for v, objs in free:
            implied = self._implied_range(v, eff, pred_sorts)
            if implied != objs:
                guards.append(f"{emap[v]} in {self.sort_of(objs, f'{a.name}_{v}')}")
        lits = " & ".join(("" if lit.positive else "~") + self.atom(lit.pred, lit.args, emap)
                          for lit in eff.literals)
        cond_text = "" if isinstance(cond, FTrue) else self.formula(cond, emap, etaken, 4,
                                                                    inside)
        conds = guards + ([cond_text] if cond_text else [])
        suffix = f" if {' & '.join(conds)}" if conds else ""
        return f"{head} causes {lits}{suffix}."

    def _noop_guards(self, cases: Sequence[tuple[tuple[Term, Term], ...]],
                     vmap: Mapping[str, str]) -> list[str]:
        """Conjuncts of a precondition that leave out the no-op instances of `noop_cases`:
        `X != Y` for one equality, `~(X = Y & ...)` for more, `false` when every instance is
        a no-op."""
        guards: list[str] = []
        for case in cases:
            if not case:
                return ["false"]
            eqs = [FEq(x, y) for x, y in case]
            guard = FNot(eqs[0] if len(eqs) == 1 else FAnd(tuple(eqs)))
            guards.append(self.formula(guard, dict(vmap), set(), 4))
        return guards

    def _implied_range(self, var: str, eff: CondEffect, pred_sorts: Mapping[str, list[str]]
                       ) -> frozenset[str]:
        """What `.sc` lets a free effect variable range over: the intersection of the sorts
        of the argument positions it fills in the axiom."""
        result: frozenset[str] | None = None
        atoms: list[tuple[str, tuple[Term, ...]]] = [(x.pred, x.args) for x in eff.literals]
        atoms.extend(atoms_of(eff.cond))
        for pred, args in atoms:
            for i, t in enumerate(args):
                if t == ("?", var):
                    objs = self._sort_members(pred_sorts[pred][i])
                    result = objs if result is None else result & objs
        return result if result is not None else frozenset(self.task.objects)


@frozen
class _Guard:
    """An action's reachable-instance guard (`Writer._reachable`): its rigid ("" when no
    instance is listed), how many instances it lists, and the size of each parameter's
    sort."""

    rigid: str
    count: int
    sizes: Mapping[str, int]

    def needed(self, variables: Iterable[str]) -> bool:
        """Whether rules over these parameters' sorts would be larger than the list."""
        return math.prod(self.sizes.get(v, 1) for v in set(variables)) > self.count

    def atom(self, a: Action, vmap: Mapping[str, str]) -> str:
        return f"{self.rigid}({', '.join(vmap[p] for p, _ in a.params)})"


def _aux_nodes(f: Formula, params: set[str], positive: bool) -> Iterator[set[str]]:
    """The action parameters of each quantifier of `f` that the compiler collects in an
    auxiliary predicate (`forall`, or `exists` in a negative position)."""
    if isinstance(f, FNot):
        yield from _aux_nodes(f.body, params, not positive)
    elif isinstance(f, FAnd | FOr):
        for part in f.parts:
            yield from _aux_nodes(part, params, positive)
    elif isinstance(f, FImply):
        yield from _aux_nodes(f.left, params, not positive)
        yield from _aux_nodes(f.right, params, positive)
    elif isinstance(f, FQuant):
        if (f.kind == "forall") == positive:
            yield variables(f) & params
        yield from _aux_nodes(f.body, params, positive)


def _swap_patterns(n: int) -> list[tuple[str, ...]]:
    """The labellings of `n` positions by O, X or _ (other) with an O or an X, one of each
    pair that swapping O and X maps into each other."""
    patterns: list[tuple[str, ...]] = []
    for labels in itertools.product(("O", "X", "_"), repeat=n):
        if "O" not in labels and "X" not in labels:
            continue
        mirror = tuple({"O": "X", "X": "O"}.get(lab, lab) for lab in labels)
        if mirror in patterns or labels in patterns:
            continue
        patterns.append(labels)
    return patterns


def _section(out: list[str], heading: Sequence[str], lines: Sequence[str]) -> None:
    """Append a section of the text: its heading, its lines and a blank line (nothing when
    it has no lines)."""
    if lines:
        out.extend(heading)
        out.extend(lines)
        out.append("")


def _chunks(items: Sequence[str], size: int) -> Iterator[Sequence[str]]:
    for i in range(0, len(items), size):
        yield items[i:i + size]
