(define (problem maintenance-p01) (:domain maintenance-scheduling-domain)
(:objects d1 d2 - day
  ap1 ap2 - airport
  plane1 plane2 - plane)
(:init
  (today d1)
  (today d2)
  (next d1 d2)
  (at plane1 d1 ap2)
  (at plane1 d2 ap1)
  (at plane2 d2 ap2)
  (at plane2 d1 ap2))
(:goal (and (done plane1) (done plane2))))
