(define (problem TPP-p05) (:domain TPP-Propositional)
(:objects
  goods0 - goods
  truck0 - truck
  market0 - market
  depot1 - depot
  level0 level1 - level)
(:init
  (next level1 level0)
  (connected depot1 market0)
  (connected market0 depot1)
  (at truck0 depot1)
  (stored goods0 level0)
  (loaded goods0 truck0 level0)
  (ready-to-load goods0 market0 level0)
  (on-sale goods0 market0 level1))
(:goal (and (stored goods0 level1))))
