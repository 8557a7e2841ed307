shared touching : {yes, no}.

% The checker must report exactly (line:column: words of the message):
% expect 1:1: shared fluent touching must be relational
