(define (problem movie-x-p03) (:domain movie-strips)
(:objects c0 c1 c2 c3 c4 c5 c6 c7 d0 d1 d2 d3 d4 d5 d6 d7 p0 p1 p2 p3 p4 p5 p6 p7 z0 z1 z2 z3 z4 z5 z6 z7 k0 k1 k2 k3 k4 k5 k6 k7)
(:init (chips c0) (chips c1) (chips c2) (chips c3) (chips c4) (chips c5) (chips c6) (chips c7) (dip d0) (dip d1) (dip d2) (dip d3) (dip d4) (dip d5) (dip d6) (dip d7) (pop p0) (pop p1) (pop p2) (pop p3) (pop p4) (pop p5) (pop p6) (pop p7) (cheese z0) (cheese z1) (cheese z2) (cheese z3) (cheese z4) (cheese z5) (cheese z6) (cheese z7) (crackers k0) (crackers k1) (crackers k2) (crackers k3) (crackers k4) (crackers k5) (crackers k6) (crackers k7) (counter-at-other-than-two-hours))
(:goal (and (movie-rewound) (counter-at-zero) (have-chips) (have-dip) (have-pop) (have-cheese) (have-crackers))))
