; The shortest plan by steps (a-d, 1 step) is not the cheapest (a-b-c-d, cost 3 against 10).
(define (problem cost-functions-1)
  (:domain cost-functions)
  (:objects a b c d - place)
  (:init (at a) (road a b) (road b c) (road c d) (road a d)
         (= (road-length a b) 1) (= (road-length b c) 1) (= (road-length c d) 1)
         (= (road-length a d) 10) (= (total-cost) 0))
  (:goal (at d))
  (:metric minimize (total-cost)))
