; eight trucks cross a link together: "cross" names the eight of a convoy and two places
; (10 parameters); the static convoy relation ties them, so relaxed reachability finds a
; few instances where the sorts allow millions, and the forall over every truck makes an
; auxiliary predicate over all ten parameters
(define (domain convoy)
  (:requirements :strips :typing :negative-preconditions :equality :universal-preconditions :disjunctive-preconditions)
  (:types truck place)
  (:predicates (at ?t - truck ?p - place) (link ?a - place ?b - place)
               (convoy ?a ?b ?c ?d ?e ?f ?g ?h - truck) (crossed ?t - truck))
  (:action cross
    :parameters (?a ?b ?c ?d ?e ?f ?g ?h - truck ?from ?to - place)
    :precondition (and (convoy ?a ?b ?c ?d ?e ?f ?g ?h) (link ?from ?to)
                       (at ?a ?from) (at ?b ?from) (at ?c ?from) (at ?d ?from)
                       (at ?e ?from) (at ?f ?from) (at ?g ?from) (at ?h ?from)
                       (not (crossed ?a))
                       (forall (?x - truck) (or (= ?x ?a) (= ?x ?b) (= ?x ?c) (= ?x ?d) (= ?x ?e) (= ?x ?f) (= ?x ?g) (= ?x ?h) (not (at ?x ?from)))))
    :effect (and (not (at ?a ?from)) (not (at ?b ?from)) (not (at ?c ?from))
                 (not (at ?d ?from)) (not (at ?e ?from)) (not (at ?f ?from))
                 (not (at ?g ?from)) (not (at ?h ?from))
                 (at ?a ?to) (at ?b ?to) (at ?c ?to) (at ?d ?to)
                 (at ?e ?to) (at ?f ?to) (at ?g ?to) (at ?h ?to) (crossed ?a))))
