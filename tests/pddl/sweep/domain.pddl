; Sweep (ADL): a robot moves through open doors, opens doors with a key, and may finish only
; when every room is clean or blocked. Existential, universal and disjunctive preconditions,
; implication, negation and a domain constant.
(define (domain sweep)
  (:requirements :typing :negative-preconditions :disjunctive-preconditions
                 :existential-preconditions :universal-preconditions :equality)
  (:types room door - object)
  (:constants hall - room)
  (:predicates (at ?r - room) (clean ?r - room) (blocked ?r - room) (open ?d - door)
               (connects ?d - door ?a - room ?b - room) (has-key) (finished))
  (:action move
    :parameters (?a - room ?b - room)
    :precondition (and (at ?a) (not (= ?a ?b))
                       (exists (?d - door) (and (connects ?d ?a ?b) (open ?d))))
    :effect (and (at ?b) (not (at ?a))))
  (:action unlock
    :parameters (?d - door ?a - room ?b - room)
    :precondition (and (at ?a) (connects ?d ?a ?b) (not (open ?d)) (has-key))
    :effect (open ?d))
  (:action take-key
    :parameters ()
    :precondition (and (at hall) (not (has-key)))
    :effect (has-key))
  (:action sweep
    :parameters (?r - room)
    :precondition (and (at ?r) (not (clean ?r)) (imply (blocked ?r) (has-key)))
    :effect (clean ?r))
  (:action finish
    :parameters ()
    :precondition (and (at hall) (forall (?r - room) (or (clean ?r) (blocked ?r))))
    :effect (finished)))
