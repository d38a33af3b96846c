"""The ``kernelsym`` command: one module per subcommand, argument parsing apart from the work.

Each subcommand module defines ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``;
heavy imports (numba, matplotlib) happen inside ``run`` so that ``--help`` stays fast.
"""

from __future__ import annotations

from kernelsym.cli import leanimports
from kernelsym.cli.common import dispatch

COMMANDS = {
    "list": "kernelsym.cli.list_cmd",
    "analyse": "kernelsym.cli.analyse",
    "criteria": "kernelsym.cli.criteria",
    "figures": "kernelsym.cli.figures",
    "bench": "kernelsym.cli.bench",
    "report": "kernelsym.cli.report",
    "dispersion": "kernelsym.cli.dispersion",
    "export": "kernelsym.cli.export",
    "design": "kernelsym.cli.design",
}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``kernelsym``; returns the exit code (0 ok, 2 bad input, 3 unstable run)."""
    leanimports.install()
    return dispatch("kernelsym", COMMANDS, argv, "Symbolic and numeric analysis of SPH kernels.")


def script() -> None:
    """The installed ``kernelsym`` script: :func:`main`, then the fast exit of :mod:`kernelsym.cli.fastexit`."""
    from kernelsym.cli.fastexit import run

    run(main)


if __name__ == "__main__":
    raise SystemExit(main())
