"""The options ``sph wave`` and ``sph pairing`` share: one kernel, the lattice's h/d and size, the backend, --json."""

from __future__ import annotations

from kernelsym.cli.common import add_json_argument, add_kernel_arguments


def add_lattice_arguments(parser, extra) -> None:
    """One kernel (an id, default b-spline, --kernel, --expr or --file), ``--alpha``, ``--particles``, the
    scene's own options (``extra(parser)``), ``--backend`` and ``--json``."""
    add_kernel_arguments(parser, many=False)
    parser.add_argument("--alpha", type=float, default=1.3, metavar="A", help="h/d (default 1.3)")
    parser.add_argument("--particles", type=int, default=64, metavar="N", help="particles in the box (default 64)")
    extra(parser)
    parser.add_argument("--backend", choices=("numba", "reference"), default="numba",
                        help="numba pair loops (default) or the numpy all-pairs reference")
    add_json_argument(parser)
