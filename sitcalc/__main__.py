"""`python -m sitcalc` behaves as `cpmp`."""

from sitcalc.tools.cli import main

raise SystemExit(main())
