; Two classes of interchangeable objects that fill two parameters of one action (untyped,
; with type predicates, as in IPC mystery): each parameter gets a symmetry clause over its
; own class (ann and bob; apple and pear: carl and plum differ by a static fact), and each
; class needs a sort of its own.
(define (domain two-classes)
  (:requirements :strips)
  (:predicates (person ?p) (food ?f) (vip ?p) (spicy ?f) (hungry ?p) (has ?f) (fed ?p))
  (:action eat
    :parameters (?p ?f)
    :precondition (and (person ?p) (food ?f) (hungry ?p) (has ?f))
    :effect (and (not (hungry ?p)) (not (has ?f)) (fed ?p)))
  (:action treat
    :parameters (?p ?f)
    :precondition (and (vip ?p) (spicy ?f) (has ?f))
    :effect (and (not (has ?f)) (fed ?p))))
