% Commuting steps (docs/pddl.md, "Commuting steps and two passes"). The caller adds the
% facts in base (sitcalc/pddl/commute.py): co_idx(A,I), the index I of ground action A (1..N), co_max(N),
% and co_read(A,F) / co_write(A,F), the fluents A reads (precondition, effect conditions)
% and writes (effects). Two actions are independent when neither writes a fluent the other
% reads or writes: both orders of them are executable in the same states and reach the
% same state. An action may not follow an independent one of a larger index: of the plans
% that differ only by such swaps one is kept, so no plan length is lost.

#program base.
#defined co_idx/2.  #defined co_read/2.  #defined co_write/2.  #defined co_max/1.
co_touch(A,F) :- co_read(A,F).
co_touch(A,F) :- co_write(A,F).

#program step(t).
% co_w(F,t) / co_r(F,t): the action of step t writes / reads F; co_ge(I,t): its index is I
% or more.
co_w(F,t) :- occurs(A,t), co_write(A,F).
co_r(F,t) :- occurs(A,t), co_read(A,F).
co_ge(I,t) :- occurs(A,t), co_idx(A,I).
co_ge(I-1,t) :- co_ge(I,t), I > 1.
% co_dep(B,t): action B at step t would depend on the action of step t-1.
co_dep(B,t) :- co_touch(B,F), co_w(F,t-1).
co_dep(B,t) :- co_write(B,F), co_r(F,t-1).
:- occurs(B,t), co_idx(B,I), co_ge(I+1,t-1), not co_dep(B,t).
