sort a = b + {x}.
sort b = a + {y}.

% The checker must report exactly (line:column: words of the message):
% expect 1:10: sorts a and b are defined in terms of each other
