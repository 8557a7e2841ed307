; Action costs given by static functions (as in IPC 2008 elevators and parking): :action-costs
; allows them in (increase (total-cost) ...) and the initial state; cpmp ignores both.
(define (domain cost-functions)
  (:requirements :strips :typing :action-costs)
  (:types place)
  (:predicates (at ?p - place) (road ?a ?b - place))
  (:functions (total-cost) - number
              (road-length ?a ?b - place) - number)
  (:action drive
    :parameters (?a ?b - place)
    :precondition (and (at ?a) (road ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (road-length ?a ?b)))))
