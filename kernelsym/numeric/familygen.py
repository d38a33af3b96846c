"""Code generation for a kernel *family*: w(q; p) with its parameters p as arguments of the generated numba code.

Beside :func:`kernelsym.numeric.codegen.numeric` (one module per kernel, parameters fixed, its output
unchanged by this module), :func:`numeric_family` prints a family's pieces once, with the parameter
vector ``p`` (float64 array, in the order of ``params``) as an argument of every function, so that
an optimiser evaluates a new parameter value in microseconds instead of generating and compiling a
kernel per candidate. The generated module holds

* ``integral(p)``: the 1D normalisation integral I(p) = \\int_{-R}^{R} w(|x|; p) dx (Eq. 1), so
  sigma_1(p) = 1/I(p);
* ``wdw(q, p)``: (w(q; p), w'(q; p)) of the *bare* family, one ``if q < k1: ... elif ...`` chain as in
  :mod:`kernelsym.numeric.codegen`, 0 beyond the support; ``d2w(q, p)``; ``w_array``, ``dw_array``,
  ``d2w_array(qs, p)``: the same over an array;
* ``sums(p, s, alpha, reach, M, N)``: the lattice sums of the 1D-normalised kernel, the loop of
  :func:`kernelsym.numeric.lattice.lattice_sums` in 1D (Eqs. 5-6 and 9-10), with w_1 = w / I(p);
* ``deviations(p, s, alpha, reach)``: (l1, l2) of Eqs. (11)-(12) from those sums.

The loops are part of the generated module (the kernel is a global there, as in the SPH pair
loops of ``sph.solver.loopgen``), so numba inlines ``wdw`` and ``cache=True`` holds. The same
grid therefore gives the l1, l2 that ``kernelsym criteria`` computes for the kernel with those
parameter values, up to rounding (the two print the same pieces differently: ~1e-15 relative in
M and N). The source is deterministic and names its own file ``f_<id>_<sha256[:12]>.py`` in
:func:`kernelsym.numeric.codegen.cache_dir` ``/family``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.numeric.codegen import _fold, _lit, _load, _Printer, cache_dir
from kernelsym.outfiles import digest, write_generated
from kernelsym.symbols import q

__all__ = ["FamilyCode", "generate_family_source", "numeric_family"]


@dataclass(frozen=True)
class FamilyCode:
    """The compiled functions of a family (see the module docstring); ``p`` is a float64 array."""

    params: tuple[str, ...]
    integral: object
    wdw: object
    w_array: object
    dw_array: object
    d2w_array: object
    sums: object
    deviations: object
    support: float
    source: str
    module_path: str


def _print(expr: sp.Expr) -> str:
    if expr == 0:
        return "0.0"
    try:
        return _Printer().doprint(_fold(sp.sympify(expr)))
    except Exception as exc:  # SymPy printers raise several types for functions outside math
        raise KernelError(f"no numeric code for {expr}: {type(exc).__name__}") from None


def _local(i: int) -> sp.Symbol:
    """The name parameter i gets in the generated code: ``p_0``, ``p_1``... (a declared name has no '_', so
    it can never be shadowed by, or shadow, ``p``, ``q``, ``math`` or ``np``)."""
    return sp.Symbol(f"p_{i}", real=True)


def _locals(expr: sp.Expr, params) -> sp.Expr:
    return sp.sympify(expr).xreplace({s: _local(i) for i, s in enumerate(params)})


def _unpack(params: tuple[sp.Symbol, ...]) -> list[str]:
    return [f"    p_{i} = p[{i}]  # {s.name}" for i, s in enumerate(params)]


def _chain(name: str, doc: str, pieces, params, orders) -> str:
    """One njit function of (q, p): an if/elif chain over the pieces returning the derivatives ``orders``."""
    lines = ["@njit(cache=True)", f"def {name}(q, p):", f'    """{doc}"""']
    lines += _unpack(params)
    for i, (_, hi, expr) in enumerate(pieces):
        test = f"q < {_lit(hi)}:"
        head = f"if {test}" if i == 0 else f"elif {test}"
        lines += [f"    {head}", "        return " + ", ".join(_print(_locals(sp.diff(expr, q, n), params))
                                                      for n in orders)]
    lines += ["    else:", "        return " + ", ".join("0.0" for _ in orders)]
    return "\n".join(lines)


_LOOPS = '''@njit(cache=True)
def w_array(qs, p):
    """w(q; p) of the bare family over a float64 array."""
    out = np.empty(qs.shape[0])
    for i in range(qs.shape[0]):
        out[i] = wdw(qs[i], p)[0]
    return out


@njit(cache=True)
def dw_array(qs, p):
    """dw/dq(q; p) of the bare family over a float64 array."""
    out = np.empty(qs.shape[0])
    for i in range(qs.shape[0]):
        out[i] = wdw(qs[i], p)[1]
    return out


@njit(cache=True)
def d2w_array(qs, p):
    """d^2w/dq^2(q; p) of the bare family over a float64 array."""
    out = np.empty(qs.shape[0])
    for i in range(qs.shape[0]):
        out[i] = d2w(qs[i], p)
    return out


@njit(cache=True)
def sums(p, s, alpha, reach, M, N):
    """M and N of w_1 = w / I(p) on the 1D lattice (kernelsym.numeric.lattice, Eqs. 5-6, 9-10)."""
    sig = 1.0 / integral(p)
    for j in range(alpha.shape[0]):
        a = alpha[j]
        for i in range(s.shape[0]):
            x = s[i]
            m = 0.0
            n = 0.0
            for k in range(math.ceil(x - reach[j]), math.floor(x + reach[j]) + 1):
                d = x - k
                v, dv = wdw(abs(d) / a, p)
                m += v
                n += dv if d >= 0.0 else -dv
            M[i, j] = sig * m / a
            N[i, j] = sig * n / a


@njit(cache=True)
def deviations(p, s, alpha, reach):
    """(l1, l2) = (rms(M - 1), rms(N)) over the grid (Eqs. 11-12)."""
    M = np.empty((s.shape[0], alpha.shape[0]))
    N = np.empty((s.shape[0], alpha.shape[0]))
    sums(p, s, alpha, reach, M, N)
    return math.sqrt(np.mean((M - 1.0) ** 2)), math.sqrt(np.mean(N ** 2))'''


def generate_family_source(family_id: str, pieces, params: tuple[sp.Symbol, ...], support: sp.Expr,
                           integral: sp.Expr) -> str:
    """The Python source of a family's numeric module (deterministic).

    ``pieces`` are (lo, hi, expr) with expr in q and ``params``; ``integral`` is I(p) (Eq. 1 in 1D).
    """
    if support == sp.oo:
        raise KernelError("a family needs a finite support for its generated lattice sums")
    header = [
        "# Generated by kernelsym.numeric.familygen from the exact family: do not edit.",
        f"# family: {family_id}",
        *[f"# w(q) = {sp.sstr(e)} for {sp.sstr(lo)} <= q < {sp.sstr(hi)}" for lo, hi, e in pieces],
        "import math  # noqa: F401",
        "",
        "import numpy as np",
        "from numba import njit",
        "",
        f"PARAMS = {tuple(s.name for s in params)!r}",
        f"SUPPORT = {_lit(support)}",
    ]
    integral_fn = "\n".join(["@njit(cache=True)", "def integral(p):",
                             '    """I(p): the integral of w(|x|; p) over the line (Eq. 1, 1D)."""',
                             *_unpack(params), f"    return {_print(_locals(integral, params))}"])
    blocks = ["\n".join(header), integral_fn,
              _chain("wdw", "(w(q; p), dw/dq(q; p)) of the bare family, q >= 0.", pieces, params, (0, 1)),
              _chain("d2w", "d^2w/dq^2(q; p) of the bare family, q >= 0.", pieces, params, (2,)), _LOOPS]
    return "\n\n\n".join(blocks) + "\n"


@cache
def _compiled(source: str, family_id: str):
    """Write the source through the verified writer of generated files, then import it from that text."""
    path = cache_dir() / "family" / f"f_{re.sub(r'[^A-Za-z0-9]', '_', family_id)[:40]}_{digest(source)[:12]}.py"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_generated(path, source)
    return path, _load(path, source)


def numeric_family(family_id: str, pieces, params: tuple[sp.Symbol, ...], support: sp.Expr,
                   integral: sp.Expr) -> FamilyCode:
    """The compiled :class:`FamilyCode` of a family (generated once; numba compiles on first call or loads
    its cache)."""
    source = generate_family_source(family_id, tuple(pieces), tuple(params), support, integral)
    path, mod = _compiled(source, family_id)
    return FamilyCode(tuple(mod.PARAMS), mod.integral, mod.wdw, mod.w_array, mod.dw_array, mod.d2w_array, mod.sums,
                      mod.deviations,
                      float(mod.SUPPORT), source, str(path))
