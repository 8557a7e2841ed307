"""The `.sc` language: text -> typed AST (lexer, LALR parser, builder), AST -> text,
and the reading of formulas every later stage shares (connectives, variables)."""
