(define (problem get-paid2) (:domain briefcase-world)
  (:objects home office bank - location p d c - portable)
  (:init (at p home) (at d home) (at c office) (is-at home))
  (:goal (and (at d bank) (at c home) (at p home) (is-at office) (forall (?x - portable) (not (in ?x))))))
