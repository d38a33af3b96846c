"""``python -m kernelsym.cli`` (ends without the interpreter's teardown: see :mod:`kernelsym.cli.fastexit`)."""

from kernelsym.cli import main
from kernelsym.cli.fastexit import run

run(main)
