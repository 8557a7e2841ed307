% CPMP: the combination T(ATM, BAT) of a compiled theory (docs/asp.md) with the compact
% abstraction of a roadmap (motion/extraction/abstraction.py, docs/cpmp.md). motion/planning/cpmp.py splits this
% file at its #program lines and appends each section to the same part of the compiled
% program, together with the abstraction's facts (base) and the rules present(O,T) compiled
% from every movable obstacle's present_while formula (base for T=0, step for T=t).
%
% States are 0..n; the action of step t is done in state t-1 and leads to state t.
%   at(C,T)      the robot is in a region of class C in state T (the paper's Prealize)
%   ok(C,T)      C is usable in state T: its label is T's shared valuation and no obstacle
%                that blocks it is present in T (Pconsistent and Pfree)
%   use(M,t)     the action of step t is realized by move M: from the robot's class, within
%                state t-1 through links (reachability computed outside ASP), over a
%                transition into M's target class
%   changed(t)   the action of step t changes the shared valuation
%   realized(t)  the action of step t is realized by motion (or needs none)

#program base.
#defined labeled/1.        #defined label/1.            #defined label_atom/2.
#defined class/1.          #defined class_label/2.      #defined class_blocked/2.
#defined start_class/1.    #defined move/3.             #defined move_before/2.
#defined move_after/2.     #defined present/2.          #defined plan_step/2.

% The shared valuation over the atoms the world labels. A labeled atom the theory does not
% share is false in every state (no action can explain it); the abstraction has no class
% whose label holds one.
sval(F,0) :- labeled(F), shared(F), holds(F,0).
off_label(L,0) :- label_atom(L,F), not sval(F,0).
off_label(L,0) :- label(L), sval(F,0), not label_atom(L,F).
blocked(C,0) :- class_blocked(C,O), present(O,0).
ok(C,0) :- class_label(C,L), not off_label(L,0), not blocked(C,0).

% The robot starts in the start class (motion/planning/cpmp.py reports an error before solving when
% it is not usable in s0).
at(C,0) :- start_class(C).

#program step(t).
sval(F,t) :- labeled(F), shared(F), holds(F,t).
off_label(L,t) :- label_atom(L,F), not sval(F,t).
off_label(L,t) :- label(L), sval(F,t), not label_atom(L,F).
blocked(C,t) :- class_blocked(C,O), present(O,t).
ok(C,t) :- class_label(C,L), not off_label(L,t), not blocked(C,t).

% Does the action of step t change the shared valuation?
changed(t) :- labeled(F), shared(F), sval(F,t), not sval(F,t-1).
changed(t) :- labeled(F), shared(F), sval(F,t-1), not sval(F,t).

% A move's obstacles: on the way and over the transition in state t-1, the transition's in t.
move_blocked(M,t) :- move_before(M,O), present(O,t-1).
move_blocked(M,t) :- move_after(M,O), present(O,t).

% An action that changes the shared valuation is realized by one move M from the robot's
% class whose obstacles are absent and whose target class is usable in state t (its label is
% the valuation of t, nothing present blocks it). The source's label is the valuation of
% t-1, so the move switches exactly the shared atoms the action switches. A label change
% without an action is never a move.
{ use(M,t) : move(M,S,C), at(S,t-1), not move_blocked(M,t), ok(C,t) } 1 :- changed(t).
at(C,t) :- use(M,t), move(M,_,C).
realized(t) :- use(M,t).

% An action that changes no shared fluent does not move the robot: it stays in its region,
% which must be free in the new state (a door may not close on the arm).
at(C,t) :- at(C,t-1), not changed(t).
realized(t) :- not changed(t), at(C,t-1), ok(C,t).

% The only constraint: the action of step t must be realized.
:- occurs(A,t), not realized(t).

% A fixed plan (motion/planning/cpmp.py checks a plan step by step this way).
:- plan_step(A,t), not occurs(A,t).

#show at(C,t) : at(C,t).
#show use(M,t) : use(M,t).

#program loop(t).
% Loop-freedom (the solver's termination test) must see the robot too: two states with the
% same fluents but the robot in different classes are different states. In loop(t) with the
% rest of loop-freedom (encodings/sitcalc.lp), ground as that is.
differs(S,t) :- loopfree, S = 0..t-1, at(C,t), not at(C,S).
