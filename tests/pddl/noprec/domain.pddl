; Actions without :precondition (legal PDDL: always applicable), as in IPC movie.
(define (domain noprec)
  (:requirements :strips)
  (:predicates (rewound) (at-zero) (have ?x) (snack ?x))
  (:action rewind
    :parameters ()
    :effect (and (rewound) (not (at-zero))))
  (:action reset
    :parameters ()
    :effect (at-zero))
  (:action get
    :parameters (?x)
    :precondition (snack ?x)
    :effect (have ?x)))
