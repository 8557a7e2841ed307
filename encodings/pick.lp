% Pick and place (docs/pick.md): the combination of a compiled theory with the layered
% roadmap of a pick world (motion/pickplace/layers.py, motion/pickplace/pick.py). motion/pickplace/pick.py splits this
% file at its #program lines and appends each section to the same part of the compiled
% program, with the layered facts (base) and the present(O,T) rules of every (object, pose)
% obstacle (present while at(O,P)).
%
% The first half is the region/link/transition combination of docs/cpmp.md over the facts of
% docs/motion-facts.md (regions of every layer, prefixed by the layer: r3, h1_r3, ...). It is
% kept here rather than read from encodings/cpmp.lp because the compact abstraction that
% encoding reads merges moves that differ only in which transition they take, and a grasp
% transition's identity (which object, at which pose) is what the second half needs.
%
% States are 0..n; the action of step t is done in state t-1 and leads to state t.
%   at(R,T)      the robot is in region R in state T (one region; its layer says what it holds)
%   ok(R,T)      R is usable in state T: label = T's shared valuation, nothing present blocks it
%   reach(R,t)   within state t-1 the robot can move from at(_,t-1) to R (usable regions,
%                links whose obstacles are absent)
%   use(X,t)     the action of step t is realized by transition X (a grasp or a release)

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

% The robot starts in the start region (motion/planning/cpmp.py reports an error before solving when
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

% A fixed plan (motion/planning/cpmp.py decodes a found plan and checks a logic-only plan this way).
:- plan_step(A,t), not occurs(A,t).

#show at(R,t) : at(R,t).
#show use(X,t) : use(X,t).

#program loop(t).
% Loop-freedom (the solver's termination test) must see the robot too: two states with the
% same fluents but the robot in different regions are different states. In loop(t) with the
% rest of loop-freedom (encodings/sitcalc.lp), ground as that is.
differs(S,t) :- loopfree, S = 0..t-1, at(R,t), not at(R,S).

% The second half joins the poses of the objects to the layers, with the facts:
%   pose_of(O,P)              object O may rest at pose P (at(O,P) is a shared atom)
%   grasp_trans(X,O,P,pick)   transition X takes O from pose P into the hand (free layer to
%                             the layer holding O with one grasp; trans_on(X,holding(O)))
%   grasp_trans(X,O,P,place)  transition X puts O down at P (trans_off(X,holding(O)))
% Where an object is (at/2 of the theory, holds(at(O,P),T)) is not a region label: the region
% says only what the hand holds (holding(O), a label of every region of a held layer). So an
% object's pose may change only by a grasp or release transition at that pose, and such a
% transition is used only when the theory's action moves that object from or to that pose.

#program base.
#defined pose_of/2.   #defined grasp_trans/4.
:- holds(at(O,P),0), not pose_of(O,P).

#program step(t).
:- holds(at(O,P),t), not pose_of(O,P).
pose_off(O,P,t) :- pose_of(O,P), holds(at(O,P),t-1), not holds(at(O,P),t).
pose_on(O,P,t)  :- pose_of(O,P), holds(at(O,P),t), not holds(at(O,P),t-1).
grasped(O,P,t)  :- use(X,t), grasp_trans(X,O,P,pick).
released(O,P,t) :- use(X,t), grasp_trans(X,O,P,place).
:- pose_off(O,P,t), not grasped(O,P,t).
:- pose_on(O,P,t), not released(O,P,t).
:- grasped(O,P,t), not pose_off(O,P,t).
:- released(O,P,t), not pose_on(O,P,t).
