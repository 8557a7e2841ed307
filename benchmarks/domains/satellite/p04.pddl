(define (problem strips-sat-x-p04)
(:domain satellite)
(:objects
  satellite0 satellite1 - satellite
  instrument0 instrument1 instrument2 - instrument
  mode0 mode1 mode2 - mode
  Star0 Star1 Star2 Star3 Planet0 Planet1 Planet2 Planet3 - direction)
(:init
  (on_board instrument0 satellite0)
(supports instrument0 mode1)
(calibration_target instrument0 Star0)
(on_board instrument1 satellite1)
(supports instrument1 mode1)
(supports instrument1 mode2)
(supports instrument1 mode0)
(calibration_target instrument1 Star0)
(on_board instrument2 satellite0)
(supports instrument2 mode0)
(calibration_target instrument2 Star3)
(power_avail satellite0)
(pointing satellite0 Planet0)
(power_avail satellite1)
(pointing satellite1 Star0))
(:goal (and (have_image Planet0 mode0) (have_image Planet1 mode2) (have_image Planet2 mode2) (have_image Planet3 mode1) (pointing satellite0 Planet0))))
