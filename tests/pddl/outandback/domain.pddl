; walk to the end of a corridor, touch the far end and come back: LM-cut ignores that moving
; away deletes the start, so its bound is the way out alone (half the optimum)
(define (domain outandback)
  (:requirements :strips)
  (:predicates (at ?c) (next ?a ?b) (far ?c) (touched))
  (:action step
    :parameters (?from ?to)
    :precondition (and (at ?from) (next ?from ?to))
    :effect (and (not (at ?from)) (at ?to)))
  (:action touch
    :parameters (?c)
    :precondition (and (at ?c) (far ?c))
    :effect (touched)))
