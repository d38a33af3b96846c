"""Generated numba kernels against the exact SymPy kernel evaluated with mpmath at 50 digits.

Tolerance (stated once, never loosened): |generated - exact| <= 1e-14 |exact| where |exact| >= max|f| / 10,
and <= 1e-14 max|f| near zeros (where no printing can keep relative digits), for f = w, w', w''.
Kernels whose pieces are rational functions must keep 1e-14 relative accuracy for w everywhere inside the
support, including the tail where w -> 0 like (R - q)^n (the cancellation the Horner centring avoids).
"""

import hashlib
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import sigma
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.numeric import codegen
from kernelsym.numeric.codegen import generate_source, numeric
from kernelsym.symbols import q

TRANSCENDENTAL = {"gaussian", "cosine", "super-gaussian"}
# the sinc rows (0/0 at q = 0 in this file's mpmath reference): tests/test_sinc.py, with the same tolerance
CASES = [(k.id, 1) for k in catalogue.CATALOGUE if not k.id.startswith("sinc-")] + [
    (i, 3) for i in ("gaussian", "b-spline", "q-spline", "cosine", "inverse-x-2", "wendland-c2-3d")
] + [(i, 2) for i in ("b-spline", "quartic")]


def _mp_function(expr):
    """expr(q) in mpmath at the working precision, numeric constants evaluated once (50 digits)."""
    consts = {}

    def fold(e):
        if e.is_Integer or not e.args and not e.is_number:
            return e
        if e.is_number:
            return consts.setdefault(e, sp.Symbol(f"c{len(consts)}"))
        return e.func(*[fold(a) for a in e.args])

    body = fold(sp.sympify(expr))
    f = sp.lambdify([q, *consts.values()], body, "mpmath")
    return f, [mpmath.mpf(str(sp.N(c, 60))) for c in consts]


def _exact(kernel, dim, order):
    """A function x -> exact sigma_d w^(order)(x) at 50 digits, pieces chosen like the generated code."""
    sig = sigma(kernel, dim)
    exprs = kernel.derivative(order) if order else [p.expr for p in kernel.pieces]
    pieces = []
    for e, p in zip(exprs, kernel.pieces, strict=True):
        f, cs = _mp_function(sig * e)
        pieces.append((math.inf if p.hi == sp.oo else float(p.hi), f, cs))

    def value(x):
        for hi, f, cs in pieces:
            if x < hi:  # the knot rounded to double, as in the generated 'if q < k' chain
                return f(mpmath.mpf(x), *cs)
        return mpmath.mpf(0)

    return value


def _points(nk, n):
    R = nk.support if math.isfinite(nk.support) else 8.0
    xs = list(np.linspace(0.0, 1.02 * R, n))
    for k in nk.knots + ((nk.support,) if math.isfinite(nk.support) else ()):
        xs += [k, k - 1e-12, k + 1e-12, np.nextafter(k, 0.0), np.nextafter(k, math.inf)]
    return np.array(xs)


@pytest.mark.parametrize(("kernel_id", "dim"), CASES)
def test_generated_matches_mpmath(kernel_id, dim):
    kernel = catalogue.get(kernel_id)
    nk = numeric(kernel, dim)
    xs = _points(nk, 2001 if kernel.number and dim == 1 else 401)  # dense for Table 1, lighter for the rest
    with mpmath.workdps(50):
        for order, f in enumerate((nk.w, nk.dw, nk.d2w)):
            exact_f = _exact(kernel, dim, order)
            exact = [exact_f(x) for x in xs]
            err = np.array([float(abs(mpmath.mpf(f(x)) - e)) for x, e in zip(xs, exact, strict=True)])
            ex = np.abs(np.array([float(e) for e in exact]))
            scale = ex.max()
            tol = np.where(ex >= scale / 10, 1e-14 * ex, 1e-14 * scale)
            bad = np.flatnonzero(err > tol)
            assert bad.size == 0, f"order {order}: q = {xs[bad[:3]]}, error {err[bad[:3]]}, tol {tol[bad[:3]]}"
            if order == 0 and kernel_id not in TRANSCENDENTAL:
                inside = ex > 0
                assert np.all(err[inside] <= 1e-14 * ex[inside]), f"relative error {np.max(err[inside] / ex[inside])}"


def test_q_spline_tail_keeps_relative_digits():
    """Near q = 3 the Q-spline is (3 - q)^5 / 120, tiny; a Horner expansion about 0 would lose every digit."""
    w = numeric(catalogue.get("q-spline"), 1).w
    for x in (3 - 1e-3, 3 - 1e-5, np.nextafter(3.0, 0.0)):
        exact = (mpmath.mpf(3) - mpmath.mpf(x)) ** 5 / 120
        assert abs(w(x) - exact) <= 1e-14 * exact


def test_support_ends_and_one_sided_derivative_at_zero():
    quadric = numeric(catalogue.get("quadric-1"), 1)
    assert quadric.dw(0.0) == -0.75  # the paper's Table 1 value of dW/dr(0), exact
    inverse = numeric(catalogue.get("inverse-x-2"), 1)
    assert inverse.dw(0.0) == pytest.approx(-3 / (16 * (math.log(4) - 1.25)), rel=1e-15)
    assert round(inverse.dw(0.0), 2) == -1.38  # Table 1
    for kernel in catalogue.TABLE1[1:]:
        nk = numeric(kernel, 1)
        for x in (nk.support, nk.support + 0.5, 1e3):
            assert nk.w(x) == 0.0 and nk.dw(x) == 0.0 and nk.d2w(x) == 0.0
    assert numeric(catalogue.get("gaussian"), 1).support == math.inf


def test_array_and_pair_versions_equal_scalar_versions():
    nk = numeric(catalogue.get("q-spline"), 1)
    qs = np.linspace(0.0, 3.5, 301)
    for scalar, array in ((nk.w, nk.w_array), (nk.dw, nk.dw_array), (nk.d2w, nk.d2w_array)):
        assert np.array_equal(array(qs), np.array([scalar(x) for x in qs]))
    assert all(nk.wdw(x) == (nk.w(x), nk.dw(x)) for x in qs)


def test_sigma_applied_and_header_names_kernel():
    nk = numeric(catalogue.get("b-spline"), 3)
    assert nk.sigma == pytest.approx(3 / (2 * math.pi), rel=1e-16)
    assert nk.w(0.0) == pytest.approx(nk.sigma * 2 / 3, rel=1e-15)
    assert "# kernel: b-spline (B-spline), dim = 3" in nk.source
    assert "# w(q) = Piecewise((q**3/2 - q**2 + 2/3, q < 1)" in nk.source
    assert nk.source.count("def ") == 7 and "import math" in nk.source


def test_user_kernel_with_infinite_slope_at_zero():
    kernel = Kernel.from_expression("Piecewise((1 - sqrt(q), q < 1), (0, True))", 1, name="cusp")
    nk = numeric(kernel, 1)
    assert nk.w(0.0) == pytest.approx(1.5, rel=1e-15)  # sigma_1 = 1 / (2 (1 - 2/3)) = 3/2
    assert nk.dw(0.0) == -math.inf and nk.dw(0.25) == pytest.approx(-1.5, rel=1e-15)


def test_not_normalisable_in_dim_is_an_error():
    with pytest.raises(KernelError):
        numeric(catalogue.get("super-gaussian"), 3)


def test_cache_file_named_by_source_hash_and_reused(tmp_path, monkeypatch):
    monkeypatch.setenv("KERNELSYM_CACHE", str(tmp_path))
    kernel = catalogue.get("thrice")
    path = codegen._module_path(kernel, 2)
    source = path.read_text(encoding="utf-8")
    assert path.parent == tmp_path
    assert re.fullmatch(r"k_thrice_d2_[0-9a-f]{12}\.py", path.name)
    assert path.name[12:24] == hashlib.sha256(source.encode()).hexdigest()[:12]
    assert source == generate_source(kernel, 2)
    monkeypatch.setattr(codegen, "generate_source", None)  # a second lookup must not generate again
    assert codegen._module_path(kernel, 2) == path
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_generation_is_deterministic_across_processes():
    """Byte-identical source with the caches cleared, and in a fresh process with another hash seed."""
    ids = ("q-spline", "cosine", "inverse-x-2")
    first = [generate_source(catalogue.get(i), 1) for i in ids]
    numeric.cache_clear()
    assert [generate_source(catalogue.get(i), 1) for i in ids] == first
    code = ("import sys; from kernelsym import catalogue; from kernelsym.numeric.codegen import generate_source; "
            f"sys.stdout.write('\\x00'.join(generate_source(catalogue.get(i), 1) for i in {ids!r}))")
    root = str(Path(codegen.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONHASHSEED": "12345", "PYTHONPATH": root}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split("\x00") == first


def test_integer_powers_printed_as_numbas_own_products():
    """codegen writes s**m (m = 2..12) as the products of binary powering (codegen._ipow): bit for bit what
    numba computes for s**m, over signs, magnitudes, subnormals, zeros and non-finite values."""
    from numba import njit

    lines = []
    for m in range(2, 13):
        lines += [f"def pow{m}(s):\n    return s**{m}", f"def mul{m}(s):\n    return {codegen._ipow('s', m)}"]
    space = {}
    exec("\n".join(lines), space)  # noqa: S102 - test code built from integers
    rng = np.random.default_rng(7)
    s = np.concatenate([rng.uniform(-3, 3, 2000), rng.standard_normal(500) * 1e-60, 10.0 ** rng.uniform(-300, 30, 500),
                        [0.0, -0.0, 5e-324, -5e-324, 1e308, math.inf, -math.inf, math.nan, 1.0 - 2**-52]])
    for m in range(2, 13):
        a, b = njit(space[f"pow{m}"]), njit(space[f"mul{m}"])
        got = np.array([b(x) for x in s])
        want = np.array([a(x) for x in s])
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), m
    assert codegen._ipow("t", 1) == "t" and codegen._ipow("t", 5) == "(t*((t*t)*(t*t)))"


def test_rational_pieces_have_no_power_operator():
    """No ``**`` in the code of the piecewise-polynomial kernels (numba's integer-power helper not compiled)."""
    for kernel_id in ("b-spline", "q-spline", "wendland-c6-3d", "quadric-2"):
        code = [line for line in generate_source(catalogue.get(kernel_id), 1).splitlines() if not line.startswith("#")]
        assert not any("**" in line for line in code), kernel_id
