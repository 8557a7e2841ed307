"""The motion commands of `cpmp` (`roadmap`, `plan`, pick-and-place planning), the
REPL's world plug-in and the files a run writes."""
