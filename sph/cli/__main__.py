"""``python -m sph.cli``."""

from sph.cli import main

raise SystemExit(main())
