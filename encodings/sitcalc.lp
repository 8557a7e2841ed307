% The fixed part of every program compiled from a .sc theory (docs/asp.md).
% sitcalc/compile.py splits this file at its #program lines and merges each section with the
% theory's own rules of the same part.

#program base.
% Switch for the solver's termination test: states 0..n pairwise different.
#external loopfree.
% Predicates a theory may leave without rules (no warnings about them).
#defined sort/2.        #defined dom/2.          #defined rigid/1.
#defined fluent/1.      #defined functional/1.   #defined value/2.
#defined inertial/1.    #defined shared/1.       #defined action/1.
#defined holds/2.       #defined val/3.          #defined poss/2.
#defined cause_pos/2.   #defined cause_neg/2.    #defined assign/3.
#defined r_true/1.      #defined r_false/1.      #defined r_val/2.
#defined r_occ/1.       #defined goal/1.         #defined goal_reachable/0.
#defined const_t/1.      #defined poss_inline/1.    #defined idle_end/0.

% Relaxed reachability (delete relaxation with both polarities): r_true(F) / r_false(F) /
% r_val(F,V) over-approximate what holds in some reachable state, r_occ(A) the actions that
% may be executable in one. Only those are actions of the planning problem.
r_true(F)  :- holds(F,0).
r_false(F) :- fluent(F), not holds(F,0).
r_val(F,V) :- val(F,V,0).
action(A)  :- r_occ(A).

#show.

#program step(t).
% Answer sets show the plan (and nothing else: `#show.` in base). A show term per step, not
% `#show occurs/2.`, which clingo reports as unused when base is grounded alone.
#show occurs(A,t) : occurs(A,t).

% One action a step, and only a possible one (poss/2 is evaluated in state t-1). An action
% whose precondition the compiler inlined (poss_inline/1) has constraints on occurs/2 instead.
% With the base fact idle_end (added by the solver's `idle_end` option, docs/asp.md) a plan may
% end before the horizon: the steps after its last action are idle, so query(t) asks for a
% plan of length at most t. Sound only where an idle step changes nothing (every fluent
% inertial, no exogenous change): the PDDL translation.
1 { occurs(A,t) : action(A) } 1 :- not idle_end.
{ occurs(A,t) : action(A) } 1 :- idle_end.
acted(t) :- idle_end, occurs(A,t).
:- idle_end, acted(t), t > 1, not acted(t-1).
:- occurs(A,t), not poss(A,t), not poss_inline(A).

% Relational fluents defined by effect axioms: Reiter's explanation closure,
% F(do(A,S)) <-> gamma+ | F(S) & ~gamma-  (causing and cancelling leaves F true).
holds(F,t) :- cause_pos(F,t).
holds(F,t) :- inertial(F), holds(F,t-1), not cause_neg(F,t).

% Functional fluents defined by effect axioms: the assigned value, or the old one.
% Two different values, or one outside the fluent's sort: the action is not executable.
assigned(F,t) :- assign(F,_,t).
val(F,V,t) :- assign(F,V,t), value(F,V).
val(F,V,t) :- inertial(F), val(F,V,t-1), not assigned(F,t).
:- assign(F,V,t), not value(F,V).
:- assigned(F,t), #count{ V : assign(F,V,t) } > 1.

% Functional fluents defined by successor state axioms: exactly one value, in the sort.
:- functional(F), not inertial(F), #count{ V : val(F,V,t) } != 1.
:- val(F,V,t), not inertial(F), not value(F,V).

#program check(t).
% The goal is required at t exactly when the solver assigns query(t) true.
#external query(t).
:- query(t), not goal(t).

#program loop(t).
% Loop-freedom (external loopfree): state t differs from every earlier state. Only the
% solver's termination test reads these rules, and they grow with the square of the
% horizon: searching for plans of at most t steps (idle_end), the solver grounds loop(1..t)
% only when that test first runs, and loop(t) with every later step; otherwise loop(t)
% with step(t) (docs/asp.md).
differs(S,t) :- loopfree, S = 0..t-1, holds(F,t), not holds(F,S).
differs(S,t) :- loopfree, S = 0..t-1, holds(F,S), not holds(F,t).
differs(S,t) :- loopfree, S = 0..t-1, val(F,V,t), not val(F,V,S).
:- loopfree, S = 0..t-1, not differs(S,t).
