; Typed transport (ADL): a type hierarchy, a domain constant, :quantified-preconditions, an
; implication under forall, an existential precondition and goal, a universal negative goal and
; a conditional effect (repair drops what the vehicle holds at the depot).
(define (domain typed-transport)
  (:requirements :typing :quantified-preconditions :negative-preconditions :equality :conditional-effects)
  (:types truck plane - vehicle
          vehicle package - thing
          city location - object
          airport - location)
  (:constants depot - location)
  (:predicates (at ?x - thing ?l - location) (in ?p - package ?v - vehicle)
               (in-city ?l - location ?c - city) (broken ?v - vehicle))
  (:action load
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (at ?p ?l) (at ?v ?l) (not (broken ?v)))
    :effect (and (in ?p ?v) (not (at ?p ?l))))
  (:action unload
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (in ?p ?v) (at ?v ?l))
    :effect (and (at ?p ?l) (not (in ?p ?v))))
  (:action drive
    :parameters (?t - truck ?from ?to - location ?c - city)
    :precondition (and (at ?t ?from) (in-city ?from ?c) (in-city ?to ?c) (not (= ?from ?to)))
    :effect (and (at ?t ?to) (not (at ?t ?from))))
  (:action fly
    :parameters (?a - plane ?from ?to - airport)
    :precondition (and (at ?a ?from) (not (= ?from ?to))
                       (forall (?p - package) (imply (in ?p ?a) (not (at ?p depot)))))
    :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action repair
    :parameters (?v - vehicle)
    :precondition (and (broken ?v) (exists (?l - location) (and (at ?v ?l) (= ?l depot))))
    :effect (and (not (broken ?v))
                 (forall (?p - package) (when (in ?p ?v) (at ?p depot))))))
