"""The CLIs' refusal of numba's SciPy-BLAS and cffi start-up probes (kernelsym.cli.leanimports)."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
from kernelsym.cli import leanimports
leanimports.install()
import numpy as np
from numba import njit

@njit
def f(a, b):
    return np.convolve(a, b)

a, b = np.arange(5.0), np.array([0.5, -1.0, 2.0])
got = f(a, b)
report = {"scipy.linalg": "scipy.linalg" in sys.modules, "cffi": "cffi" in sys.modules,
          "convolve_ok": bool(np.array_equal(got, np.convolve(a, b)))}
import scipy.linalg.cython_blas                  # still importable afterwards
import scipy.optimize
report["scipy_after"] = "scipy.linalg" in sys.modules
try:
    import cffi
    report["cffi_after"] = True
except ImportError:
    report["cffi_after"] = None                  # not installed here
print(json.dumps(report))
"""


def _report(env=None):
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, **(env or {})}, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_numba_starts_without_scipy_blas_and_cffi_which_stay_importable():
    report = _report()
    assert report["scipy.linalg"] is False and report["cffi"] is False
    assert report["convolve_ok"] is True
    assert report["scipy_after"] is True and report["cffi_after"] in (True, None)


def test_opt_out_restores_numbas_probes():
    report = _report({"KERNELSYM_FULL_IMPORTS": "1"})
    assert report["scipy.linalg"] is True and report["convolve_ok"] is True
