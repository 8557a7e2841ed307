(define (problem schedule-p01)
(:domain schedule)
(:objects a0 - part
  circular oblong - ashape
  blue yellow red black - colour
  one two - width
  front back - anorient)
(:init
  (can-orient drill-press front)
  (can-orient punch front)
  (can-orient drill-press back)
  (can-orient punch back)
  (has-paint immersion-painter red)
  (has-paint spray-painter red)
  (has-paint spray-painter blue)
  (has-bit drill-press one)
  (has-bit punch one)
  (has-bit punch two)
  (shape a0 oblong)
  (temperature a0 cold)
  (surface-condition a0 rough)
  (painted a0 blue))
(:goal (and (surface-condition a0 smooth) (shape a0 cylindrical))))
