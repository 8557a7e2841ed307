(define (problem movie-x-p01) (:domain movie-strips)
(:objects c0 d0 p0 z0 k0)
(:init (chips c0) (dip d0) (pop p0) (cheese z0) (crackers k0) (counter-at-other-than-two-hours))
(:goal (and (movie-rewound) (counter-at-zero) (have-chips) (have-dip) (have-pop) (have-cheese) (have-crackers))))
