"""`python -m sitcalc` behaves as `cpmp`."""

from .cli import main

raise SystemExit(main())
