"""Refuse two optional imports that numba makes at start-up and this project never uses.

When numba's CPU target starts (the first compile or cache load of a process) it probes for

* SciPy's BLAS (``numba.np.arraymath._check_blas`` imports ``scipy.linalg.cython_blas``, which loads
  all of ``scipy.linalg``: about 0.2 s). The probe only decides whether numba's ``np.convolve`` /
  ``np.correlate`` inner product calls BLAS ``dot`` or a plain loop; no compiled code of kernelsym
  or sph calls either. SciPy's linear algebra itself stays available (numba's ``np.linalg`` functions
  import it when they are compiled; ``kernelsym design`` imports SciPy directly);
* cffi (``numba.core.typing.cffi_utils`` imports ``cffi`` and with it ``pycparser``: about 0.12 s), to
  type calls of cffi functions, which no compiled code here makes.

:func:`install` puts a finder on ``sys.meta_path`` that raises ImportError for exactly those two
imports when they come from those two numba call sites (found by walking the importing frames) and
for nothing else; numba handles the ImportError (its documented behaviour without SciPy or cffi).
Compiled code and results are unchanged. The CLIs install it (``KERNELSYM_FULL_IMPORTS=1`` turns it
off); the library does not.
"""

from __future__ import annotations

import os
import sys

# (module refused, numba module whose start-up asks for it, function there or None for module level)
REFUSED = (
    ("scipy.linalg", "numba.np.arraymath", "_check_blas"),
    ("cffi", "numba.core.typing.cffi_utils", "<module>"),
)


class _LeanFinder:
    """A meta-path finder that refuses :data:`REFUSED` imports from numba's start-up probes only."""

    def find_spec(self, fullname, path=None, target=None):
        for name, module, function in REFUSED:
            if fullname == name and _asked_by(module, function):
                raise ImportError(f"{name} not loaded for numba's start-up probe (kernelsym.cli.leanimports)",
                                  name=name)
        return None


def _asked_by(module: str, function: str) -> bool:
    frame = sys._getframe(2)
    while frame is not None:
        if frame.f_code.co_name == function and frame.f_globals.get("__name__") == module:
            return True
        frame = frame.f_back
    return False


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once; not with ``KERNELSYM_FULL_IMPORTS=1``)."""
    if os.environ.get("KERNELSYM_FULL_IMPORTS") == "1":
        return
    if not any(isinstance(finder, _LeanFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _LeanFinder())
