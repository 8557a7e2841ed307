(define (problem roverprob-p01) (:domain Rover)
(:objects
  general - Lander
  rover0 - rover
  rover0store - store
  camera0 - camera
  colour high_res low_res - mode
  waypoint0 waypoint1 waypoint2 - waypoint
  objective0 - objective)
(:init
  (at_lander general waypoint0)
(channel_free general)
(visible waypoint0 waypoint1)
(visible waypoint1 waypoint0)
(visible waypoint0 waypoint2)
(visible waypoint2 waypoint0)
(visible waypoint1 waypoint2)
(visible waypoint2 waypoint1)
(available rover0)
(at rover0 waypoint0)
(store_of rover0store rover0)
(empty rover0store)
(equipped_for_soil_analysis rover0)
(equipped_for_rock_analysis rover0)
(equipped_for_imaging rover0)
(on_board camera0 rover0)
(calibration_target camera0 objective0)
(supports camera0 colour)
(supports camera0 high_res)
(can_traverse rover0 waypoint0 waypoint1)
(can_traverse rover0 waypoint1 waypoint0)
(can_traverse rover0 waypoint0 waypoint2)
(can_traverse rover0 waypoint2 waypoint0)
(can_traverse rover0 waypoint1 waypoint2)
(can_traverse rover0 waypoint2 waypoint1)
(visible_from objective0 waypoint0)
(visible_from objective0 waypoint1)
(at_soil_sample waypoint1)
(at_soil_sample waypoint2)
(at_rock_sample waypoint2))
(:goal (and (communicated_soil_data waypoint1))))
