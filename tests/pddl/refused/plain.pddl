(define (domain plain)
  (:requirements :strips)
  (:predicates (at ?x))
  (:action go :parameters (?x) :precondition () :effect (at ?x)))
