sort box = {a, b, c}.
fluent holder(box) : {hand, table}.
initially holder(a) = hand.

% The checker must report exactly (line:column: words of the message):
% expect 2:1: functional fluent holder has no initial value for holder(b), holder(c)
