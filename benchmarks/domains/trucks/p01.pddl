(define (problem truck-p01) (:domain Trucks)
(:objects truck1 - truck
  package1 - package
  l1 l2 - location
  t0 t1 t2 t3 - time
  a1 - truckarea)
(:init
  (connected l1 l2)
  (connected l2 l1)
  (free a1 truck1)
  (next t0 t1)
  (next t1 t2)
  (next t2 t3)
  (le t0 t0)
  (le t0 t1)
  (le t0 t2)
  (le t0 t3)
  (le t1 t1)
  (le t1 t2)
  (le t1 t3)
  (le t2 t2)
  (le t2 t3)
  (le t3 t3)
  (time-now t0)
  (at truck1 l1)
  (at package1 l1))
(:goal (and (delivered package1 l2 t3))))
