"""kernelsym: symbolic and numeric analysis of SPH kernels.

Pipeline: ``Kernel`` (SymPy, exact) -> ``analysis`` (exact) -> ``codegen`` (numba)
-> ``criteria`` -> ``report`` / figures -> CLI.
"""

from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel, Piece
from kernelsym.symbols import q

__version__ = "0.1.0"
__all__ = ["Kernel", "KernelError", "Piece", "q", "__version__"]
