(define (problem fridge-p01) (:domain fridge-domain)
 (:objects f0 - fridge c0a c0b - compressor s0-0 - screw)
 (:init (fridge-on f0) (attached c0a f0) (covers c0a f0) (fits c0a f0) (fits c0b f0) (ok c0b) (screwed s0-0) (holds s0-0 c0a) (holds s0-0 c0b))
 (:goal (and (fridge-on f0) (attached c0b f0) (forall (?s - screw) (screwed ?s)))))
