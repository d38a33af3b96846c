"""Import a generated kernel module (:mod:`kernelsym.numeric.codegen`) from its file, without SymPy.

Generated modules are imported as ``kernelsym_generated.<file stem>`` from their verified text (never
re-read from disk after the check, no bytecode file). :mod:`kernelsym.numeric.codegen` uses
:func:`load` for the modules it writes; a process handed a module another process generated (the
compile helper, ``sph.solver.precompile``) uses :func:`load_verified`, which needs neither SymPy nor
the kernel.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from kernelsym.errors import KernelError
from kernelsym.outfiles import read_verified

PACKAGE = "kernelsym_generated"


def load(path: Path, text: str):
    """Import the generated module ``path`` from its verified ``text`` (not re-read, no stale bytecode)."""
    name = f"{PACKAGE}.{path.stem}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        exec(compile(text, str(path), "exec"), module.__dict__)  # noqa: S102 - our own generated, verified source
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load_verified(path: str | Path):
    """Import the generated module file ``path`` if it matches the digest in its name (else KernelError)."""
    path = Path(path)
    text = read_verified(path)
    if text is None or not path.stem.startswith("k_"):
        raise KernelError(f"{path}: not an intact generated kernel module")
    return load(path, text)
