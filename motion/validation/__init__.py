"""Validation by exact pybullet replay of a decoded trajectory: the situations a
plan runs through, the replay client, the timing check."""
