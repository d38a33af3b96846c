"""``kernelsym export``: one kernel as a Phantom Fortran module, a C99 header or a plain Python module.

The text is :func:`kernelsym.export.export` (pure); this module selects the kernel, checks that ``--out``
can be written before anything is generated (the dispatcher checks a given ``--out``, :func:`run` the default
name), writes the file atomically and reports it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from kernelsym.cli.common import (
    EXIT_OK,
    add_json_argument,
    add_kernel_arguments,
    add_output_argument,
    check_output,
    emit_json,
    selected_kernels,
    write_atomic,
)

HELP = "export a kernel with its softening, drag and viscosity companions: Phantom module, C header or Python"
FORMATS = ("phantom", "c", "python")


def add_arguments(parser) -> None:
    add_kernel_arguments(parser, many=True)
    parser.add_argument("--format", choices=FORMATS, required=True,
                        help="phantom: Fortran module 'kernel' for Phantom's src/main; c: a C99 header; "
                             "python: a dependency-free module")
    add_output_argument(parser, "--out", help="the file to write (default: kernel_<id>.f90, .h or .py here); "
                                             "checked before anything is generated")
    add_json_argument(parser)


def source_of(args) -> str:
    """Where the kernel came from, as the generated file names it."""
    if args.expr is not None:
        return "kernelsym command line (--expr)"
    if args.file:
        return f"kernel file {Path(args.file[0]).name}"
    return "kernelsym catalogue"


def run(args) -> int:
    from kernelsym.export import export, filename

    kernel = selected_kernels(args, one=True)[0]
    out = args.out or filename(kernel, args.format)
    check_output(out, "--out")
    text = export(kernel, args.format, source_of(args))
    write_atomic(out, text)
    data = {"kernel": kernel.id, "name": kernel.name, "format": args.format, "out": str(out),
            "bytes": len(text.encode()), "sha256": hashlib.sha256(text.encode()).hexdigest()}
    emit_json(data, args.json)
    if args.json != "-":
        print(f"export: wrote {out} ({args.format}, {kernel.id}, {data['bytes']} bytes)")
    return EXIT_OK
