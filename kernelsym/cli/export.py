"""``kernelsym export``: one kernel as a Phantom Fortran module, a C99 header or a plain Python module.

The text is :func:`kernelsym.export.export` (pure); this module selects the kernel, checks that ``--out``
can be written before anything is generated, writes the file atomically and reports it.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from kernelsym.cli.common import EXIT_OK, add_json_argument, add_kernel_arguments, emit_json, selected_kernels
from kernelsym.errors import KernelError

HELP = "export a kernel with its softening, drag and viscosity companions: Phantom module, C header or Python"
FORMATS = ("phantom", "c", "python")


def add_arguments(parser) -> None:
    add_kernel_arguments(parser, many=True)
    parser.add_argument("--format", choices=FORMATS, required=True,
                        help="phantom: Fortran module 'kernel' for Phantom's src/main; c: a C99 header; "
                             "python: a dependency-free module")
    parser.add_argument("--out", metavar="FILE",
                        help="the file to write ('-' for stdout; default kernel_<id>.f90/.h/.py here)")
    add_json_argument(parser)


def check_writable(path: str, option: str = "--out") -> Path:
    """``path`` as a Path when a file can be written there; a KernelError saying why not otherwise."""
    target = Path(path)
    if target.is_dir():
        raise KernelError(f"{option} {path!r} is a directory: give a file name")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise KernelError(f"{option} {path!r}: folder {str(folder)!r} does not exist: create it first")
    if not os.access(folder, os.W_OK | os.X_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise KernelError(f"{option} {path!r} is not writable: choose another path")
    return target


def source_of(args) -> str:
    """Where the kernel came from, as the generated file names it."""
    if args.expr is not None:
        return "kernelsym command line (--expr)"
    if args.file:
        return f"kernel file {Path(args.file[0]).name}"
    return "kernelsym catalogue"


def run(args) -> int:
    from kernelsym.cli.common import write_atomic
    from kernelsym.export import export, filename

    kernels = selected_kernels(args)
    if len(kernels) != 1:
        raise KernelError(f"export takes one kernel, got {len(kernels)}: give one id, --expr or --file "
                          "(kernelsym report --export DIR exports several)")
    kernel = kernels[0]
    out = args.out or filename(kernel, args.format)
    if out != "-":
        check_writable(out)
    if args.json == "-" and out == "-":
        raise KernelError("--out - and --json - both use stdout: give one of them a file")
    text = export(kernel, args.format, source_of(args))
    if out == "-":
        print(text, end="")
    else:
        try:
            write_atomic(out, text)
        except OSError as exc:
            raise KernelError(f"cannot write {out!r}: {exc.strerror or exc}") from None
    data = {"kernel": kernel.id, "name": kernel.name, "format": args.format, "out": out,
            "bytes": len(text.encode()), "sha256": hashlib.sha256(text.encode()).hexdigest()}
    emit_json(data, args.json)
    if out != "-" and args.json != "-":
        print(f"export: wrote {out} ({args.format}, {kernel.id}, {data['bytes']} bytes)")
    return EXIT_OK
