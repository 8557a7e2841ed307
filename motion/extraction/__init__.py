"""FindActionFromMP: the CPMP facts read off a labeled roadmap (each fact defined
once), the compact abstraction, and the cache of what is derived from a roadmap."""
