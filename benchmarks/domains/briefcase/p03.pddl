(define (problem get-paid3) (:domain briefcase-world)
  (:objects l1 l2 l3 l4 - location o1 o2 o3 o4 - portable)
  (:init (at o1 l1) (at o2 l2) (at o3 l3) (at o4 l4) (is-at l1))
  (:goal (and (at o1 l2) (at o2 l3) (at o3 l4) (at o4 l1) (is-at l1) (forall (?x - portable) (not (in ?x))))))
