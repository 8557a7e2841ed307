% Landmark constraints for a compiled theory (docs/pddl.md, "Lower bound and landmarks").
% The caller adds the facts in base: lm(I) for every landmark I, lm_act(I,A) for each ground
% action A of it, lm_count(K), the number of landmarks, and lm_max_slack(S) (below). A
% landmark is a set of actions of which every plan does at least one, and no action belongs
% to two landmarks (LM-cut's cuts with unit costs are disjoint). Both constraints hold for
% every plan, so they change no plan; they let the solver refute short horizons by counting:
% K landmarks need K different steps.

#program base.
#defined lm/1.  #defined lm_act/2.  #defined lm_count/1.  #defined lm_max_slack/1.
lm_any(A) :- lm_act(_,A).

#program step(t).
% lm_hit(I,t): landmark I was hit at some step 1..t.
lm_hit(I,t) :- occurs(A,t), lm_act(I,A).
lm_hit(I,t) :- lm_hit(I,t-1), lm(I).
% lm_waste(t): step t hits no landmark for the first time. Its action is in no landmark, or
% in one hit before, or (plans of at most t steps, idle_end) there is no action. Every other
% step hits exactly one landmark first (landmarks are disjoint), so a plan of at most t steps
% that hits all K landmarks wastes at most t - K steps.
lm_waste(t) :- occurs(A,t), not lm_any(A).
lm_waste(t) :- occurs(A,t), lm_act(I,A), lm_hit(I,t-1).
lm_waste(t) :- idle_end, not acted(t).

#program check(t).
% Required only where the goal is (query(t)): the loop-free test is not affected.
:- query(t), lm(I), not lm_hit(I,t).
% The count only where at most lm_max_slack(S) steps are free (t - K <= S): with more, it
% prunes little and slows clingo down. Counting the wasted steps rather than the first hits
% (the same bound) lets clingo propagate: once t - K steps are wasted, every action that
% would waste one more is ruled out at every other step (docs/pddl.md).
:- query(t), lm_count(K), lm_max_slack(S), t - K <= S,
   #count{ T : lm_waste(T), T = 1..t } > t - K.
