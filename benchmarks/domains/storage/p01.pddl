(define (problem storage-p01) (:domain Storage-Propositional)
(:objects
  depot0-1-1 container-0-0 - storearea
  hoist0 - hoist
  crate0 - crate
  container0 - container
  depot0 - depot
  loadarea - transitarea)
(:init
  (connected depot0-1-1 loadarea)
  (connected loadarea depot0-1-1)
  (in depot0-1-1 depot0)
  (on crate0 container-0-0)
  (in crate0 container0)
  (in container-0-0 container0)
  (connected loadarea container-0-0)
  (connected container-0-0 loadarea)
  (at hoist0 depot0-1-1)
  (available hoist0))
(:goal (and (in crate0 depot0))))
