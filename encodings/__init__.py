"""ASP encodings shipped with CPMP (package data)."""
