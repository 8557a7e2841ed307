(define (problem transport-p01) (:domain transport)
(:objects
  city-loc-0 city-loc-1 city-loc-2 - location
  truck-0 - vehicle
  package-0 - package
  capacity-0 capacity-1 capacity-2 - capacity-number)
(:init
  (capacity-predecessor capacity-0 capacity-1)
  (capacity-predecessor capacity-1 capacity-2)
  (road city-loc-0 city-loc-1)
  (road city-loc-1 city-loc-0)
  (road city-loc-0 city-loc-2)
  (road city-loc-2 city-loc-0)
  (road city-loc-1 city-loc-2)
  (road city-loc-2 city-loc-1)
  (at truck-0 city-loc-0)
  (capacity truck-0 capacity-2)
  (at package-0 city-loc-1))
(:goal (and (at package-0 city-loc-0))))
