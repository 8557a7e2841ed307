(define (domain reach)
  (:requirements :strips :derived-predicates)
  (:predicates (edge ?a ?b) (path ?a ?b))
  (:derived (path ?a ?b) (edge ?a ?b)))
