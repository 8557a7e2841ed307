(define (problem fridge-p03) (:domain fridge-domain)
 (:objects f0 f1 - fridge c0a c0b c1a c1b - compressor s0-0 s0-1 s1-0 s1-1 - screw)
 (:init (fridge-on f0) (attached c0a f0) (covers c0a f0) (fits c0a f0) (fits c0b f0) (ok c0b) (screwed s0-0) (holds s0-0 c0a) (holds s0-0 c0b) (screwed s0-1) (holds s0-1 c0a) (holds s0-1 c0b) (fridge-on f1) (attached c1a f1) (covers c1a f1) (fits c1a f1) (fits c1b f1) (ok c1b) (screwed s1-0) (holds s1-0 c1a) (holds s1-0 c1b) (screwed s1-1) (holds s1-1 c1a) (holds s1-1 c1b))
 (:goal (and (fridge-on f0) (attached c0b f0) (fridge-on f1) (attached c1b f1) (forall (?s - screw) (screwed ?s)))))
