"""``python -m sph.cli`` (ends without the interpreter's teardown: see :mod:`kernelsym.cli.fastexit`)."""

from kernelsym.cli.fastexit import run
from sph.cli import main

run(main)
