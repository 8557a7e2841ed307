; A courier: only the package the goal names needs moving. load/unload of the other one,
; stamp and seal add nothing the goal needs (seal even takes a package out of the truck):
; no shortest plan has them, and the planning translation leaves them out.
(define (domain courier)
  (:requirements :strips :typing)
  (:types place pkg)
  (:predicates (truck-at ?l - place) (at ?p - pkg ?l - place) (in ?p - pkg)
               (road ?a ?b - place) (stamped ?p - pkg) (sealed ?p - pkg))
  (:action drive
   :parameters (?a ?b - place)
   :precondition (and (truck-at ?a) (road ?a ?b))
   :effect (and (truck-at ?b) (not (truck-at ?a))))
  (:action load
   :parameters (?p - pkg ?l - place)
   :precondition (and (truck-at ?l) (at ?p ?l))
   :effect (and (in ?p) (not (at ?p ?l))))
  (:action unload
   :parameters (?p - pkg ?l - place)
   :precondition (and (truck-at ?l) (in ?p))
   :effect (and (at ?p ?l) (not (in ?p))))
  (:action stamp
   :parameters (?p - pkg)
   :precondition (in ?p)
   :effect (stamped ?p))
  (:action seal
   :parameters (?p - pkg)
   :precondition (stamped ?p)
   :effect (and (sealed ?p) (not (in ?p)))))
