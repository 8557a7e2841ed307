"""Pick and place: movable objects in the world file, roadmap layers per held
object and grasp, the layered problem, its decoding and its replay."""
