% A hand-written plasp-style STRIPS encoding: the baseline for the compiled programs.
%
% Instance facts (written by benchmarks/ipc.py from the grounded PDDL task, only actions that
% relaxed reachability can fire):
%   init(F)    F is true in the initial state      goal(F)   F must hold at the end
%   action(A)  A is a ground action                pre(A,F)  A needs F
%   add(A,F)   A makes F true                      del(A,F)  A makes F false
%
% The parts and the externals are those the solver's incremental loop expects
% (docs/asp.md): base, step(t), check(t), loop(t), query(t) and loopfree, and occurs(A,t)
% for plans.
% Delete before add: an action that adds and deletes F leaves it true.

#program base.
holds(F,0) :- init(F).
#external loopfree.
#show occurs/2.

#program step(t).
1 { occurs(A,t) : action(A) } 1.
:- occurs(A,t), pre(A,F), not holds(F,t-1).
deleted(F,t) :- occurs(A,t), del(A,F).
holds(F,t) :- occurs(A,t), add(A,F).
holds(F,t) :- holds(F,t-1), not deleted(F,t).

#program check(t).
#external query(t).
:- query(t), goal(F), not holds(F,t).

#program loop(t).
% loop-freedom, as in the compiled programs: state t differs from every earlier state
% (ground only once the solver's termination test runs)
differs(S,t) :- loopfree, S = 0..t-1, holds(F,t), not holds(F,S).
differs(S,t) :- loopfree, S = 0..t-1, holds(F,S), not holds(F,t).
:- loopfree, S = 0..t-1, not differs(S,t).
