(define (problem TPP-p06) (:domain TPP-Propositional)
(:objects
  goods0 goods1 - goods
  truck0 - truck
  market0 market1 - market
  depot1 - depot
  level0 level1 level2 - level)
(:init
  (next level1 level0)
  (next level2 level1)
  (connected depot1 market0)
  (connected depot1 market1)
  (connected market0 depot1)
  (connected market0 market1)
  (connected market1 market0)
  (at truck0 depot1)
  (stored goods0 level0)
  (loaded goods0 truck0 level0)
  (ready-to-load goods0 market0 level0)
  (on-sale goods0 market0 level1)
  (ready-to-load goods0 market1 level0)
  (on-sale goods0 market1 level1)
  (stored goods1 level0)
  (loaded goods1 truck0 level0)
  (ready-to-load goods1 market0 level0)
  (on-sale goods1 market0 level1)
  (ready-to-load goods1 market1 level0)
  (on-sale goods1 market1 level0))
(:goal (and (stored goods0 level1) (stored goods1 level1))))
