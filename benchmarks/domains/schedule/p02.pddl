(define (problem schedule-p02)
(:domain schedule)
(:objects a0 a1 - part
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
  (painted a0 blue)
  (shape a1 oblong)
  (temperature a1 cold)
  (surface-condition a1 smooth)
  (painted a1 blue))
(:goal (and (shape a0 cylindrical) (surface-condition a0 smooth) (surface-condition a1 polished) (painted a1 red))))
