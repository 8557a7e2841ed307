% CPMP: the combination T(ATM, BAT) of a compiled theory (docs/asp.md) with the motion facts
% extracted from a roadmap (docs/motion-facts.md). motion/cpmp.py splits this file at its
% #program lines and appends each section to the same part of the compiled program, together
% with the motion facts (base) and the rules present(O,T) compiled from every movable
% obstacle's present_while formula (base for T=0, step for T=t). docs/cpmp.md explains it.
%
% States are 0..n; the action of step t is done in state t-1 and leads to state t.
%   at(R,T)      the robot is in region R in state T (the paper's Prealize, one region)
%   ok(R,T)      R is usable in state T: its label is T's shared valuation and no obstacle
%                that blocks R is present in T (Pconsistent and Pfree)
%   reach(R,t)   within state t-1, before the action of step t, the robot can move from
%                at(_,t-1) to R through usable regions and links whose obstacles are absent
%   use(X,t)     the action of step t is realized by transition X
%   changed(t)   the action of step t changes the shared valuation
%   realized(t)  the action of step t is realized by motion (or needs none)

#program base.
#defined labeled/1.        #defined movable/1.          #defined obstacle_when/2.
#defined region/1.         #defined region_label/2.     #defined region_blocked/2.
#defined start_region/1.   #defined link/3.             #defined link_needs_clear/2.
#defined transition/3.     #defined trans_on/2.         #defined trans_off/2.
#defined trans_needs_clear/2.                           #defined present/2.
#defined plan_step/2.

% The shared valuation over the atoms the world labels. A labeled atom the theory does not
% share is false in every state (no action can explain it), so regions where it holds are
% never usable.
sval(F,0) :- labeled(F), shared(F), holds(F,0).
mismatch(R,0) :- region_label(R,F), not sval(F,0).
mismatch(R,0) :- region(R), sval(F,0), not region_label(R,F).
blocked(R,0) :- region_blocked(R,O), present(O,0).
ok(R,0) :- region(R), not mismatch(R,0), not blocked(R,0).
link_blocked(L,0) :- link_needs_clear(L,O), present(O,0).
trans_blocked(X,0) :- trans_needs_clear(X,O), present(O,0).

% The robot starts in the start region (motion/cpmp.py reports an error before solving when
% that region is not usable in s0).
at(R,0) :- start_region(R).

#program step(t).
sval(F,t) :- labeled(F), shared(F), holds(F,t).
mismatch(R,t) :- region_label(R,F), not sval(F,t).
mismatch(R,t) :- region(R), sval(F,t), not region_label(R,F).
blocked(R,t) :- region_blocked(R,O), present(O,t).
ok(R,t) :- region(R), not mismatch(R,t), not blocked(R,t).
link_blocked(L,t) :- link_needs_clear(L,O), present(O,t).
trans_blocked(X,t) :- trans_needs_clear(X,O), present(O,t).

% Does the action of step t change the shared valuation?
changed(t) :- labeled(F), shared(F), sval(F,t), not sval(F,t-1).
changed(t) :- labeled(F), shared(F), sval(F,t-1), not sval(F,t).

% Moves within state t-1 (not plan steps): through usable regions and crossable links, all
% of one label (the valuation of t-1). Only needed when the action must move the robot.
reach(R,t) :- at(R,t-1), changed(t).
reach(R2,t) :- reach(R1,t), link(R1,R2,L), not link_blocked(L,t-1), ok(R2,t-1).

% An action that changes the shared valuation is realized by one transition X: its source is
% reachable in state t-1 (so its label is the valuation of t-1), its obstacles are absent in
% t-1 and in t (the arc is crossed as the action happens), and its target is usable in state
% t (label = the valuation of t, free in t). Since
% trans_on/trans_off are the difference of the two region labels, they are then exactly the
% shared atoms the action switches. A label change without an action is never a move.
{ use(X,t) : transition(X,S,R), reach(S,t), not trans_blocked(X,t-1),
             not trans_blocked(X,t), ok(R,t) } 1 :- changed(t).
at(R,t) :- use(X,t), transition(X,_,R).
realized(t) :- use(X,t).

% An action that changes no shared fluent does not move the robot: it stays in its region,
% which must be free in the new state (a door may not close on the arm).
at(R,t) :- at(R,t-1), not changed(t).
realized(t) :- not changed(t), at(R,t-1), ok(R,t).

% The only constraint: the action of step t must be realized.
:- occurs(A,t), not realized(t).

% A fixed plan (motion/cpmp.py decodes a found plan and checks a logic-only plan this way).
:- plan_step(A,t), not occurs(A,t).

#show at(R,t) : at(R,t).
#show use(X,t) : use(X,t).

#program loop(t).
% Loop-freedom (the solver's termination test) must see the robot too: two states with the
% same fluents but the robot in different regions are different states. In loop(t) with the
% rest of loop-freedom (encodings/sitcalc.lp), ground as that is.
differs(S,t) :- loopfree, S = 0..t-1, at(R,t), not at(R,S).
