(define (problem ZTRAVEL-p02)
(:domain zeno-travel)
(:objects
  plane0 - aircraft
  person0 person1 - person
  city0 city1 city2 - city
  fl0 fl1 fl2 fl3 - flevel)
(:init
  (next fl0 fl1)
(next fl1 fl2)
(next fl2 fl3)
(at plane0 city0)
(fuel-level plane0 fl0)
(at person0 city0)
(at person1 city0))
(:goal (and (at person0 city1) (at person1 city1) (at plane0 city1))))
