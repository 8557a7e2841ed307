(define (problem e3) (:domain edge3)
  (:objects a b - room x y - ball)
  (:init (robot a) (in x a) (in y b))
  (:goal (and (exists (?r - room) (and (in x ?r) (in y ?r))) (not (lit a)) (forall (?b - ball) (painted ?b)))))
