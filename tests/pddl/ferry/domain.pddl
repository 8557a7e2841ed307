; Ferry (untyped STRIPS with equality): one ferry carries one car at a time.
(define (domain ferry)
  (:requirements :strips :equality)
  (:predicates (not-eq ?x ?y) (car ?c) (place ?p) (at-ferry ?l) (at ?c ?l) (empty-ferry)
               (on ?c))
  (:action sail
    :parameters (?from ?to)
    :precondition (and (place ?from) (place ?to) (at-ferry ?from) (not (= ?from ?to)))
    :effect (and (at-ferry ?to) (not (at-ferry ?from))))
  (:action board
    :parameters (?car ?loc)
    :precondition (and (car ?car) (place ?loc) (at ?car ?loc) (at-ferry ?loc) (empty-ferry))
    :effect (and (on ?car) (not (at ?car ?loc)) (not (empty-ferry))))
  (:action debark
    :parameters (?car ?loc)
    :precondition (and (car ?car) (place ?loc) (on ?car) (at-ferry ?loc))
    :effect (and (at ?car ?loc) (empty-ferry) (not (on ?car)))))
