(define (problem storage-p02) (:domain Storage-Propositional)
(:objects
  depot0-1-1 depot0-1-2 depot0-1-3 container-0-0 container-0-1 - storearea
  hoist0 - hoist
  crate0 crate1 - crate
  container0 - container
  depot0 - depot
  loadarea - transitarea)
(:init
  (connected depot0-1-1 depot0-1-2)
  (connected depot0-1-2 depot0-1-1)
  (connected depot0-1-2 depot0-1-3)
  (connected depot0-1-3 depot0-1-2)
  (connected depot0-1-1 loadarea)
  (connected loadarea depot0-1-1)
  (in depot0-1-1 depot0)
  (in depot0-1-2 depot0)
  (in depot0-1-3 depot0)
  (on crate0 container-0-0)
  (in crate0 container0)
  (in container-0-0 container0)
  (connected loadarea container-0-0)
  (connected container-0-0 loadarea)
  (on crate1 container-0-1)
  (in crate1 container0)
  (in container-0-1 container0)
  (connected loadarea container-0-1)
  (connected container-0-1 loadarea)
  (at hoist0 depot0-1-1)
  (available hoist0)
  (clear depot0-1-2)
  (clear depot0-1-3)
  (compatible crate0 crate1)
  (compatible crate1 crate0))
(:goal (and (in crate0 depot0) (in crate1 depot0))))
