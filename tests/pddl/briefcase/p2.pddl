(define (problem briefcase-2)
  (:domain briefcase)
  ; one move carries both objects: a lower bound that charged each conditional effect
  ; separately would say 2
  (:objects home office - location
            dictionary paycheck - portable)
  (:init (is-at home) (at dictionary home) (at paycheck home) (in paycheck) (in dictionary))
  (:goal (and (at dictionary office) (at paycheck office))))
