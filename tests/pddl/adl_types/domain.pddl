; `:adl` alone, with a type hierarchy: in PDDL `:adl` implies `:typing` (IPC 2000 miconic
; full ADL declares only `:adl`).
(define (domain adl-types)
  (:requirements :adl)
  (:types vehicle - object truck - vehicle place - object)
  (:predicates (at ?v - vehicle ?p - place) (visited ?p - place))
  (:action drive
    :parameters (?t - truck ?from ?to - place)
    :precondition (and (at ?t ?from) (not (= ?from ?to)))
    :effect (and (at ?t ?to) (not (at ?t ?from))
                 (when (not (visited ?to)) (visited ?to)))))
