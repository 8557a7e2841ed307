; Empty preconditions written as () and as (and) (legal PDDL: always applicable), as in the
; IPC 1998 movie domain (`reset-counter :precondition ()`).
(define (domain emptyprec)
  (:requirements :strips)
  (:predicates (rewound) (at-zero) (have ?x) (snack ?x))
  (:action rewind
    :parameters ()
    :precondition (and)
    :effect (and (rewound) (not (at-zero))))
  (:action reset
    :parameters ()
    :precondition ()
    :effect (at-zero))
  (:action get
    :parameters (?x)
    :precondition (snack ?x)
    :effect (have ?x)))
