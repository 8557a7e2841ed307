; Four interchangeable blocks: build any tower of three on a block that is on the table.
(define (problem symblocks-1)
  (:domain blocks)
  (:requirements :existential-preconditions)
  (:objects a b c d)
  (:init (clear a) (clear b) (clear c) (ontable a) (ontable b) (on d c) (ontable c)
         (clear d) (handempty))
  (:goal (and (handempty)
              (exists (?x ?y ?z) (and (on ?x ?y) (on ?y ?z) (ontable ?z) (clear ?x))))))
