% Landmark constraints for a compiled theory (docs/asp.md, "Landmarks"); the caller adds the
% facts in base: lm(I) for every landmark I, lm_act(I,A) for each ground action A of it, and
% lm_count(K), the number of landmarks. A landmark is a set of actions of which every plan
% does at least one, and no action belongs to two landmarks (LM-cut's cuts with unit costs
% are disjoint). Both constraints hold for every plan, so they change no plan; they only let
% the solver refute short horizons by counting: k landmarks need k different steps.

#program base.
#defined lm/1.  #defined lm_act/2.  #defined lm_count/1.

#program step(t).
% lm_hit(I,t): landmark I was hit at some step 1..t.
lm_hit(I,t) :- occurs(A,t), lm_act(I,A).
lm_hit(I,t) :- lm_hit(I,t-1), lm(I).
% lm_new(t): step t hits a landmark for the first time (at most one: landmarks are disjoint).
lm_new(t) :- occurs(A,t), lm_act(I,A), not lm_hit(I,t-1).

#program check(t).
% Required only where the goal is (query(t)): the loop-free test is not affected.
:- query(t), lm(I), not lm_hit(I,t).
:- query(t), lm_count(K), #count{ T : lm_new(T), T = 1..t } < K.
