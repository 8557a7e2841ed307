"""The roadmap: PRM's graph in batch (or OMPL's), its edge checks (local, forked or
on Ray), the on-disk cache and the EF-space projection."""
