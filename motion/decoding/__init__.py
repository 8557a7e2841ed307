"""Decoding an abstract plan: shortest roadmap paths per step, the joint-space
trajectory, its time parameterization and the trajectory file."""
