fluent locked.
action lock.
locked(do(A, S)) <-> A = lock | locked(s0).

% The checker must report exactly (line:column: words of the message):
% expect 3:40: successor state axiom for locked is not uniform in S: it mentions s0
