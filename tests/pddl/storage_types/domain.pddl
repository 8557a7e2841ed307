; A type declared twice, as in IPC storage (`area - object`, then `area crate - surface`):
; area is a surface. Plans are checked by benchmarks/pddl_sim.py, which must read it.
(define (domain storage-types)
  (:requirements :typing)
  (:types hoist surface area - object
          storearea transitarea - area
          area crate - surface)
  (:predicates (at ?h - hoist ?a - area) (on ?c - crate ?s - surface)
               (clear ?s - surface) (connected ?a ?b - area) (holding ?h - hoist ?c - crate)
               (free ?h - hoist))
  (:action move
    :parameters (?h - hoist ?from ?to - area)
    :precondition (and (at ?h ?from) (connected ?from ?to))
    :effect (and (not (at ?h ?from)) (at ?h ?to)))
  (:action lift
    :parameters (?h - hoist ?c - crate ?s - surface ?a - area)
    :precondition (and (at ?h ?a) (free ?h) (on ?c ?s) (clear ?c))
    :effect (and (not (on ?c ?s)) (clear ?s) (not (free ?h)) (holding ?h ?c)))
  (:action drop
    :parameters (?h - hoist ?c - crate ?s - surface ?a - area)
    :precondition (and (at ?h ?a) (holding ?h ?c) (clear ?s))
    :effect (and (on ?c ?s) (not (clear ?s)) (free ?h) (not (holding ?h ?c)))))
