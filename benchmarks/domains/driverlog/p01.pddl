(define (problem DLOG-p01)
 (:domain driverlog)
 (:objects
  driver0 - driver
  truck0 - truck
  package0 - obj
  s0 s1 s2 p0-1 p1-2 - location)
 (:init
  (link s0 s1)
(link s1 s0)
(link s1 s2)
(link s2 s1)
(link s0 s2)
(link s2 s0)
(path s0 p0-1)
(path p0-1 s0)
(path s1 p0-1)
(path p0-1 s1)
(path s1 p1-2)
(path p1-2 s1)
(path s2 p1-2)
(path p1-2 s2)
(at driver0 s0)
(at truck0 s2)
(empty truck0)
(at package0 s0))
 (:goal (and (at package0 s1) (at driver0 s0))))
