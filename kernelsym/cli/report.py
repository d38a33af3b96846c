"""``kernelsym report``: reproduce the paper (Table 1, criteria 1-3, Figs. 2-7, the shock tube) and check its claims.

With no arguments: the ten Table 1 kernels and the shock tube with the paper's four (Q-spline,
Quadric 1, Quadric 2, Quartic), into ``report/`` (``report.tex``, ``report.pdf`` where LaTeX is
installed, ``report.json``, ``figures/``). User kernels (``--expr``, ``--file``) join the Table 1
kernels in every table and figure, and the shock tube.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from kernelsym import orphans
from kernelsym.cli.common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    add_json_argument,
    add_kernel_arguments,
    add_output_argument,
    catalogue_ids,
    emit_json,
    make_folder,
    progress,
    selected_kernels,
)
from kernelsym.errors import KernelError

HELP = "the LaTeX/PDF report: the paper's tables, figures and shock tube regenerated, its claims checked"
PAPER_SHOCKTUBE = ("q-spline", "quadric-1", "quadric-2", "quartic")
OWN_FILES = ("report*", "figures", "figures/*")
"""What the report writes into --out itself (report.tex/.pdf/.json/.log, the manifest, figures/): no other output
may be one of them."""
STAGING = (".figures-", ".latex-")
"""The report's staging folders in --out (kernelsym.report, kernelsym.report.pdf): a killed report leaves them."""


def add_arguments(parser) -> None:
    add_kernel_arguments(parser, many=True)
    add_output_argument(parser, "--out", kind="dir", default="report", contains=OWN_FILES,
                        help="output folder (default: report; its parent must exist)")
    add_output_argument(parser, "--export", kind="dir", contains=("kernel_*.f90", "kernel_*.h", "kernel_*.py"),
                        help="also write each kernel's Phantom module, C header and Python module into DIR "
                             "(kernelsym export), e.g. report/export beside the PDF; its parent must exist or be "
                             "the --out folder")
    parser.add_argument("--shocktube", metavar="KERNEL,...",
                        help="kernels for the shock tube, comma-separated; 'table1' for the ten Table 1 kernels, "
                             "'none' for no shock tube (default: the paper's four among the selected kernels, and "
                             "every user kernel)")
    parser.add_argument("--particles", metavar="N", type=int, default=400,
                        help="shock-tube particles, a multiple of 5 (default: the paper's 400)")
    parser.add_argument("--pdf", action=argparse.BooleanOptionalAction, default=True,
                        help="compile report.pdf where LaTeX is installed (default: yes)")
    parser.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                        help="draw the figures (default: yes)")
    parser.add_argument("--placement", choices=("cell", "edge", "liu"), default="cell",
                        help="shock-tube particle layout (default cell centres; liu: the paper's set-up, Liu & Liu's "
                             "code); the B-spline is shown in both cell and liu layouts either way")
    level = parser.add_mutually_exclusive_group()
    level.add_argument("--quick", dest="dehnen_aly", action="store_const", const="quick",
                       help="the section 'Kernels in two and three dimensions' (Dehnen & Aly's claims) at its quick "
                            "level: the relation for every kernel, simulations and cost for M4 and user kernels "
                            "(the default)")
    level.add_argument("--full", dest="dehnen_aly", action="store_const", const="full",
                       help="that section at the paper's scale: every kernel simulated on sc, bcc and fcc, the cost "
                            "of every kernel, the Gresho-Chan runs (minutes: see docs/dehnen-aly.md)")
    level.add_argument("--no-2d3d", dest="dehnen_aly", action="store_const", const=None,
                       help="leave that section out")
    parser.set_defaults(dehnen_aly="quick")
    add_json_argument(parser)


def report_kernels(args) -> list:
    """The kernels of the tables: those named (or --all), else Table 1; user kernels always join."""
    from kernelsym.catalogue import TABLE1

    kernels = selected_kernels(args, default=tuple(k.id for k in TABLE1))
    if not catalogue_ids(args) and not args.all:
        ids = {k.id for k in kernels}
        clash = [k.id for k in TABLE1 if k.id in ids and k not in kernels]
        if clash:
            raise KernelError(f"user kernel id {clash[0]!r} is a Table 1 kernel's: give it a --name of its own")
        kernels = [k for k in TABLE1 if k.id not in ids] + kernels
    return kernels


def shock_kernels(text: str | None, kernels: list) -> list:
    """The shock-tube kernels: ``--shocktube`` ids (selected kernels first, then the catalogue), or the default."""
    from kernelsym import catalogue
    from kernelsym.report.data import source_of

    if text is None:
        paper = [k for i in PAPER_SHOCKTUBE for k in kernels if k.id == i and source_of(k) == "paper"]
        return paper + [k for k in kernels if source_of(k) == "user"]
    ids = [t.strip() for t in text.split(",") if t.strip()]
    if ids in ([], ["none"]):
        return []
    if "table1" in ids:  # shorthand for the ten Table 1 kernels, in the paper's order
        at = ids.index("table1")
        ids[at:at + 1] = [k.id for k in catalogue.TABLE1]
    by_id = {k.id: k for k in kernels}
    out = []
    for i in dict.fromkeys(ids):
        out.append(by_id[i] if i in by_id else catalogue.get(i))
    return out


def run(args) -> int:
    from kernelsym.report import make_report

    if args.particles < 5 or args.particles % 5:
        raise KernelError(f"--particles must be a positive multiple of 5 (4/5 go left), got {args.particles}")
    kernels = report_kernels(args)
    shock = shock_kernels(args.shocktube, kernels)
    if shock:  # the shock tubes' sizes refused before the analysis starts (sph.limits)
        from sph.cli.sweep import check_sizes

        check_sizes(shock, [args.particles], [None])

    def say(line: str) -> None:
        progress(f"report: {line}")

    def warn(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    command = shlex.join(getattr(args, "argv", None) or ["kernelsym", "report"])
    out = make_folder(args.out)
    with orphans.hold(out, "kernelsym report") as held:  # held until the process ends, kill -9 included
        if held:  # no live report uses this folder: what a killed one left is stale
            for folder in (out, out / "figures"):
                orphans.reclaim(folder, also=STAGING)
        files = make_report(kernels, shock, out, pdf=args.pdf, figures=args.figures, particles=args.particles,
                            placement=args.placement, command=command, progress=None if args.quiet else say,
                            warn=warn, export_dir=args.export, dehnen_aly=args.dehnen_aly)
    emit_json(files.data, args.json)
    if not args.quiet:
        pages = files.data.get("output", {}).get("pages")
        made = [str(files.tex)] + ([f"{files.pdf} ({pages} pages)"] if files.pdf else []) + [str(files.json)]
        verdicts = [c["verdict"] for c in files.data["claims"]]
        summary = ", ".join(f"{verdicts.count(v)} {v}" for v in dict.fromkeys(
            ("reproduced", "partly", "not reproduced", "not checkable")))
        print(f"report: wrote {', '.join(made)}; claims: {summary}; {files.data['timing']['total']:.1f} s",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return incomplete(files.data.get("failures") or [], files.json)


def incomplete(failures: list[dict], json_path) -> int:
    """EXIT_OK, or EXIT_INCOMPLETE with one line naming the failed sections: the report was written without them."""
    if not failures:
        return EXIT_OK
    named = ", ".join(dict.fromkeys(f"{f['stage']} of {f['kernel']}" for f in failures))
    print(f"error: the report is incomplete: {len(failures)} section{'s' * (len(failures) > 1)} failed ({named}); "
          f"the rest was written (see 'failures' in {json_path})", file=sys.stderr, flush=True)
    return EXIT_INCOMPLETE
