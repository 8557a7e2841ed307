(define (problem movie-x-p02) (:domain movie-strips)
(:objects c0 c1 c2 d0 d1 d2 p0 p1 p2 z0 z1 z2 k0 k1 k2)
(:init (chips c0) (chips c1) (chips c2) (dip d0) (dip d1) (dip d2) (pop p0) (pop p1) (pop p2) (cheese z0) (cheese z1) (cheese z2) (crackers k0) (crackers k1) (crackers k2) (counter-at-other-than-two-hours))
(:goal (and (movie-rewound) (counter-at-zero) (have-chips) (have-dip) (have-pop) (have-cheese) (have-crackers))))
