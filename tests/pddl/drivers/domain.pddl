; A mutex group whose parts do not share objects (as in IPC driverlog): "X is at one place,
; or driving one truck, or in one truck" holds for drivers and packages alike, but no object
; is both a driver (driving ?d ?t) and a package (in ?p ?t), so that pair of the group says
; nothing and is not written.
(define (domain drivers)
  (:requirements :strips :typing)
  (:types location locatable - object
          driver package truck - locatable)
  (:predicates (at ?x - locatable ?l - location) (driving ?d - driver ?t - truck)
               (in ?p - package ?t - truck) (road ?a ?b - location))
  (:action board
    :parameters (?d - driver ?t - truck ?l - location)
    :precondition (and (at ?d ?l) (at ?t ?l))
    :effect (and (not (at ?d ?l)) (driving ?d ?t)))
  (:action alight
    :parameters (?d - driver ?t - truck ?l - location)
    :precondition (and (driving ?d ?t) (at ?t ?l))
    :effect (and (not (driving ?d ?t)) (at ?d ?l)))
  (:action load
    :parameters (?p - package ?t - truck ?l - location)
    :precondition (and (at ?p ?l) (at ?t ?l))
    :effect (and (not (at ?p ?l)) (in ?p ?t)))
  (:action unload
    :parameters (?p - package ?t - truck ?l - location)
    :precondition (and (in ?p ?t) (at ?t ?l))
    :effect (and (not (in ?p ?t)) (at ?p ?l)))
  (:action drive
    :parameters (?t - truck ?a ?b - location ?d - driver)
    :precondition (and (at ?t ?a) (driving ?d ?t) (road ?a ?b))
    :effect (and (not (at ?t ?a)) (at ?t ?b))))
