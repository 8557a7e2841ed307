(define (problem corridor11) (:domain outandback)
  (:objects c0 c1 c2 c3 c4 c5 c6 c7 c8 c9 c10 c11)
  (:init (at c0) (far c11) (next c0 c1) (next c1 c0) (next c1 c2) (next c2 c1) (next c2 c3) (next c3 c2) (next c3 c4) (next c4 c3) (next c4 c5) (next c5 c4) (next c5 c6) (next c6 c5) (next c6 c7) (next c7 c6) (next c7 c8) (next c8 c7) (next c8 c9) (next c9 c8) (next c9 c10) (next c10 c9) (next c10 c11) (next c11 c10))
  (:goal (and (touched) (at c0))))
