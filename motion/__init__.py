"""The motion half of CPMP: worlds, collision checking, roadmaps and fact extraction."""
