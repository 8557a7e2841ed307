(define (problem briefcase-1)
  (:domain briefcase)
  (:objects home office bank - location
            dictionary paycheck - portable)
  (:init (is-at home) (at dictionary home) (at paycheck home) (in paycheck))
  (:goal (and (at dictionary office) (at paycheck bank) (not (in dictionary)) (is-at home))))
