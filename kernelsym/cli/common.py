"""Shared CLI plumbing: one-line errors, kernel selection, JSON output.

Used by both the ``kernelsym`` and the ``sph`` commands.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from kernelsym.errors import KernelError
from kernelsym.outfiles import dumps, write_atomic

EXIT_OK, EXIT_USAGE, EXIT_UNSTABLE = 0, 2, 3
__all__ = ["dumps", "write_atomic"]  # re-exported for the CLIs


class UsageError(Exception):
    """Raised by the parser instead of printing a multi-line usage message."""


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line: ``error: ...`` and exit code 2."""

    def error(self, message):
        if "expected one argument" in message:
            message += " (a value that starts with '-' needs '=', e.g. --expr=-q**2+4)"
        raise UsageError(f"{message} (see '{self.prog} --help')")


def fail(message: str) -> int:
    """Print the one-line error and return the usage exit code."""
    print(f"error: {message}", file=sys.stderr)
    return EXIT_USAGE


def dispatch(prog: str, commands: dict[str, str], argv: list[str] | None, description: str = "") -> int:
    """Parse ``argv`` for one of ``commands`` (name -> module) and run it."""
    parser = Parser(prog=prog, description=description)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    modules = {}
    for name, module_name in commands.items():
        module = importlib.import_module(module_name)
        modules[name] = module
        module.add_arguments(sub.add_parser(name, help=module.HELP, description=module.HELP))
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            raise UsageError(f"give a command: {', '.join(commands)} (see '{prog} --help')")
        return modules[args.command].run(args)
    except (UsageError, KernelError) as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


# -- kernel selection -------------------------------------------------------------------------

def add_kernel_arguments(parser: argparse.ArgumentParser, many: bool = True) -> None:
    """KERNEL... | --all | --expr TEXT --support R [--name N] [--normalise] | --file F."""
    if many:
        parser.add_argument("kernels", nargs="*", metavar="KERNEL", help="catalogue ids (see 'kernelsym list')")
        parser.add_argument("--all", action="store_true", help="every catalogue kernel")
    parser.add_argument("--expr", metavar="TEXT",
                        help="a user kernel w(q), e.g. 'Piecewise(((1-q/2)**3, q < 2), (0, True))'")
    parser.add_argument("--support", metavar="R", help="support radius of --expr in units of h ('inf' for infinite)")
    parser.add_argument("--name", metavar="NAME", help="display name of the --expr kernel")
    parser.add_argument("--normalise", action="store_true", help="multiply the --expr shape by its exact sigma_1")
    parser.add_argument("--file", metavar="PATH", action="append", default=[], help="a kernel file (TOML); repeatable")


def user_kernels(args) -> list:
    """The kernels given by --expr/--support and --file."""
    from kernelsym.analysis.normalise import normalised
    from kernelsym.kernel import Kernel
    from kernelsym.kernelfile import loads

    kernels = []
    if args.expr is not None:
        if args.support is None:
            raise KernelError("--expr needs --support R (the support radius in units of h, or 'inf')")
        kernel = Kernel.from_expression(args.expr, args.support, name=args.name or "user kernel")
        kernels.append(normalised(kernel, 1) if args.normalise else kernel)
    elif args.support is not None:
        raise KernelError("--support goes with --expr TEXT")
    for path in args.file:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise KernelError(f"cannot read kernel file {path!r}: {exc.strerror or exc}") from None
        kernels.append(loads(text, source=path))
    return kernels


def selected_kernels(args, default: tuple[str, ...] = ()) -> list:
    """Catalogue kernels named (or --all), then user kernels; ``default`` ids when none given."""
    from kernelsym import catalogue

    users = user_kernels(args)
    ids = list(getattr(args, "kernels", []) or [])
    if getattr(args, "all", False):
        ids = list(catalogue.ids())
    if not ids and not users:
        ids = list(default)
    kernels = [catalogue.get(i) for i in ids] + users
    if not kernels:
        raise KernelError("name a kernel (see 'kernelsym list'), or give --all, --expr TEXT --support R, or --file F")
    seen = set()
    for k in kernels:
        if k.id in seen:
            raise KernelError(f"kernel id {k.id!r} given twice: give user kernels a --name of their own")
        seen.add(k.id)
    return kernels


# -- output -------------------------------------------------------------------------------------

def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json`` (stdout), ``--json -`` (stdout) or ``--json FILE``."""
    parser.add_argument("--json", nargs="?", const="-", metavar="FILE|-",
                        help="write the result as JSON to FILE, or to stdout with '-' or no value")


def emit_json(data, dest: str | None) -> None:
    """Write ``data`` as JSON to stdout (``-``) or to a file; nothing when ``dest`` is None."""
    if dest is None:
        return
    text = dumps(data)
    if dest == "-":
        sys.stdout.write(text)
    else:
        write_atomic(dest, text)


def table(rows: list[list[str]], header: list[str]) -> str:
    """A plain-text table with aligned columns."""
    cells = [header] + rows
    widths = [max(len(str(r[i])) for r in cells) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
