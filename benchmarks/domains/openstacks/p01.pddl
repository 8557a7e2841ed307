(define (problem os-p01) (:domain openstacks-propositional-ADL)
(:objects n0 n1 n2 - count
  o1 o2 - order
  p1 p2 - product)
(:init
  (next-count n0 n1)
  (next-count n1 n2)
  (stacks-avail n0)
  (waiting o1)
  (waiting o2)
  (includes o1 p1)
  (includes o2 p1)
  (includes o2 p2))
(:goal (and (shipped o1) (shipped o2))))
