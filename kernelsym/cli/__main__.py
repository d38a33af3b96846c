"""``python -m kernelsym.cli``."""

from kernelsym.cli import main

raise SystemExit(main())
