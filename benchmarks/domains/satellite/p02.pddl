(define (problem strips-sat-x-p02)
(:domain satellite)
(:objects
  satellite0 - satellite
  instrument0 instrument1 - instrument
  mode0 mode1 - mode
  Star0 Star1 Star2 Planet0 Planet1 - direction)
(:init
  (on_board instrument0 satellite0)
(supports instrument0 mode0)
(calibration_target instrument0 Star0)
(on_board instrument1 satellite0)
(supports instrument1 mode0)
(supports instrument1 mode1)
(calibration_target instrument1 Star1)
(power_avail satellite0)
(pointing satellite0 Planet1))
(:goal (and (have_image Planet0 mode0) (have_image Planet1 mode0) (pointing satellite0 Planet1))))
