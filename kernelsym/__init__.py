"""kernelsym: symbolic and numeric analysis of SPH kernels.

Pipeline: ``Kernel`` (SymPy, exact) -> ``analysis`` (exact) -> ``codegen`` (numba)
-> ``criteria`` -> ``report`` / figures -> CLI.

``Kernel``, ``Piece`` and ``q`` are imported on first use (PEP 562): importing a module of the
package that needs no SymPy (the CLI plumbing, :mod:`kernelsym.outfiles`, the compile helper of
``sph``) does not load SymPy (about 0.3 s).
"""

from kernelsym.errors import KernelError

__version__ = "0.1.0"
__all__ = ["Kernel", "KernelError", "Piece", "q", "__version__"]

_LAZY = {"Kernel": "kernelsym.kernel", "Piece": "kernelsym.kernel", "q": "kernelsym.symbols"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'kernelsym' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_LAZY])
