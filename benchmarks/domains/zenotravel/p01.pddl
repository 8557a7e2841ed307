(define (problem ZTRAVEL-p01)
(:domain zeno-travel)
(:objects
  plane0 - aircraft
  person0 - person
  city0 city1 - city
  fl0 fl1 fl2 - flevel)
(:init
  (next fl0 fl1)
(next fl1 fl2)
(at plane0 city0)
(fuel-level plane0 fl2)
(at person0 city0))
(:goal (and (at person0 city1) (at plane0 city0))))
