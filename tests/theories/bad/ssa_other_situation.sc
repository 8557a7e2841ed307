fluent locked.
action lock.
locked(do(A, S)) <-> A = lock | locked(do(A, S)).

% The checker must report exactly (line:column: words of the message):
% expect 3:40: not uniform in S: it mentions do(A, S)
