(define (problem get-paid) (:domain briefcase-world)
  (:objects home office - location p d - portable)
  (:init (at p home) (at d home) (is-at home) (in p))
  (:goal (and (at d office) (at p home) (not (in p)))))
