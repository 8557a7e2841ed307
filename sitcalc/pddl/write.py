"""Writing the `.sc` theory of a prepared task: sorts, rigids, fluents, actions with their
`poss` and effect axioms, the initial situation, state invariants and goals, with the
optional symmetry breaking (write_symmetry.py), no-op guards, relevance and
reachable-instance guards (write_guards.py) and state invariants (write_invariants.py) of
the planning translation. Each formula node writes its own text (`Formula.sc`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen
from sitcalc.pddl.model import (
    TRUE,
    CondEffect,
    FAnd,
    FEq,
    FNot,
    FQuant,
    FTrue,
    atoms_of,
    conjuncts,
)
from sitcalc.pddl.names import NameMap, Names, chunks, sc_name, var_name
from sitcalc.pddl.noops import noop_cases
from sitcalc.pddl.relevance import relevant_actions
from sitcalc.pddl.write_guards import (
    Guard,
    reach_guard,
    reachable_decls,
    relevance_decls,
    relevance_guard,
)
from sitcalc.pddl.write_invariants import invariant_lines
from sitcalc.pddl.write_symmetry import symmetry_decls, symmetry_texts

if TYPE_CHECKING:
    from sitcalc.pddl.invariants import Invariant
    from sitcalc.pddl.model import Formula, Term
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
    # the interchangeable objects the symmetry breaking orders (PDDL names, first < second)
    symmetric: tuple[tuple[str, str], ...] = ()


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
        self.reach_guards: dict[str, Guard] = {}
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
        for atom, scope in f.scoped_atoms(env):
            self.read.add(atom.pred)
            self._use_atom(atom.pred, atom.args, scope)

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

    def formula(self, f: Formula, vmap: dict[str, str], taken: set[str], ctx: int = 0,
                guard: tuple[Guard, str] | None = None, positive: bool = True) -> str:
        """The `.sc` text of `f` in the translation's names (`Formula.sc`)."""
        return f.sc(self, vmap, taken, ctx, guard, positive)

    # ----------------------------------------------------------------- the theory

    def write(self) -> tuple[str, NameMap]:
        self.collect_usage()
        self._assign_names()
        task = self.task
        # resolve every sort before writing anything (declarations come first in the text)
        action_sorts, read_preds, pred_sorts = self._resolve_sorts()
        # quantifier and effect-variable sorts are declared while writing the axioms: write
        # them into a buffer first
        symmetry = symmetry_decls(self, pred_sorts) if self.want_symmetry else []
        useful = relevant_actions(self.prepared) if self.want_relevance else None
        reach = reachable_decls(self, action_sorts, useful) if self.want_reachable else []
        relevance = relevance_decls(self, action_sorts, useful) if self.want_relevance else []
        symmetry_texts(self, pred_sorts)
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
            for chunk in chunks(facts, 6):
                static_lines.append("  ".join(f"{x}." for x in chunk))
        _section(out, ["% ---- static predicates (no action changes them)"], static_lines)
        _section(out, ["% ---- interchangeable objects (swapping two changes no static fact "
                       "and not the goal)"], symmetry)
        _section(out, ["% ---- the action instances that can help reach the goal: they add an "
                       "atom the goal or the",
                       "% precondition of such an instance reads (listed as useful_A, or the "
                       "others as useless_A);",
                       "% the others are left out, since no shortest plan has one"],
                 relevance)
        _section(out, ["% ---- the instances of an action that relaxed reachability allows "
                       "(and that can help reach",
                       "% the goal), listed where the rules over its parameters' sorts would "
                       "be larger than the list:",
                       "% no other instance is possible in a reachable state"], reach)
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
                       "horizons early"], invariant_lines(self))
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

    # ----------------------------------------------------------------- reachable instances

    # ----------------------------------------------------------------- relevance

    def position_objects(self, pred: str, index: int) -> frozenset[str]:
        """The objects argument `index` of fluent `pred` ranges over in the translation."""
        return self.sort_members(self.position_sort(pred, index))

    def _decl(self, keyword: str, pred: str, sorts: Sequence[str], category: str = "pred"
              ) -> str:
        name = self.names.get(category, pred, "p_" if category == "pred" else "a_")
        return f"{keyword} {name}({', '.join(sorts)})." if sorts else f"{keyword} {name}."

    def _facts(self, pred: str, sorts: Sequence[str]) -> list[str]:
        members = [self.sort_members(s) for s in sorts]
        order = {o: i for i, o in enumerate(self.task.objects)}
        rows = sorted((args for name, args in self.task.init if name == pred),
                      key=lambda args: [order[a] for a in args])
        out = []
        for args in rows:
            if all(a in m for a, m in zip(args, members, strict=True)):
                out.append(self.atom(pred, tuple(("c", a) for a in args), {}))
        return out

    def sort_members(self, name: str) -> frozenset[str]:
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
                   out: list[str]) -> tuple[Guard, str] | None:
        """Append the comments and the precondition axiom of `a` to `out`; the
        reachable-instance guard the precondition's formula sits inside (or None)."""
        clauses = self.symmetry_clauses.get(a.name, [])
        cases = noop_cases(a.params, a.pre, a.effects) if self.want_noops else []
        guards = self._noop_guards(cases, vmap)
        first, inside = reach_guard(self, a, vmap, out)
        relevance = relevance_guard(self, a, vmap, out)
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

    def _effect_text(self, a: Action, eff: CondEffect, head: str, vmap: dict[str, str],
                     taken: set[str], env: dict[str, frozenset[str]],
                     pred_sorts: Mapping[str, list[str]],
                     inside: tuple[Guard, str] | None) -> str:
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
                    objs = self.sort_members(pred_sorts[pred][i])
                    result = objs if result is None else result & objs
        return result if result is not None else frozenset(self.task.objects)


def _section(out: list[str], heading: Sequence[str], lines: Sequence[str]) -> None:
    """Append a section of the text: its heading, its lines and a blank line (nothing when
    it has no lines)."""
    if lines:
        out.extend(heading)
        out.extend(lines)
        out.append("")
