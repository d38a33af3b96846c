"""A Python module with one kernel class in PySPH's kernel interface (``pysph/base/kernels.py``).

The class has what PySPH's own kernels have: ``__init__(self, dim=1)`` setting ``radius_scale`` (the support
R in units of h), ``dim`` and ``fac`` (sigma_dim: W = fac w(q) / h^dim), and

- ``kernel(self, xij=[0., 0, 0], rij=1.0, h=1.0)``: W(rij, h);
- ``dwdq(self, rij=1.0, h=1.0)``: fac dw/dq / h^dim (0 for rij <= 1e-12, as PySPH's kernels do);
- ``gradient(self, xij=[0., 0, 0], rij=1.0, h=1.0, grad=[0, 0, 0])``: grad W = dwdq / (h rij) xij into ``grad``;
- ``gradient_h(self, xij=[0., 0, 0], rij=1.0, h=1.0)``: dW/dh = -fac / h^(dim+1) (q w' + dim w);
- ``get_deltap(self)``: the first inflection point of w (where w'' turns from negative to positive), PySPH's
  spacing for the tensile correction (2/3 for M4); a kernel without one (convex from q = 0) returns
  1/hfact_d, the spacing dx/h at which it has the resolution of M4 at h/dx = 1.2 in the class's dimension.

The methods are plain Python arithmetic (if/elif, float literals, ``**`` with integer exponents, and math
functions imported by name at module level, as PySPH's kernels import ``exp``): what PySPH's translator turns
into C, OpenCL or CUDA. No numpy. The pieces are :func:`kernelsym.export.forms.functions`' (the same digits as
the Python and C exports). A dimension where the shape is not normalisable raises ValueError in ``__init__``,
as PySPH's 1D-only kernels do; infinite support is refused (PySPH needs ``radius_scale``).
"""

from __future__ import annotations

import re

import mpmath
import sympy as sp

from kernelsym.analysis.companions import companions
from kernelsym.errors import KernelError
from kernelsym.export.forms import Function, constants, functions
from kernelsym.export.printers import code, literal
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

SUFFIX = "_pysph.py"
_MATH = re.compile(r"\bmath\.([a-z0-9_]+)")
_FAC = {1: "self.fac * h1", 2: "self.fac * h1 * h1", 3: "self.fac * h1 * h1 * h1"}


def check(kernel: Kernel) -> None:
    if not kernel.compact:
        raise KernelError(f"kernel {kernel.id!r} has infinite support: a PySPH kernel needs a finite radius_scale "
                          "(truncate it with --expr ... --support R)")


def class_name(kernel: Kernel) -> str:
    """A CamelCase identifier from the id: ``b-spline`` -> ``BSpline``, ``wendland-c4-3d`` -> ``WendlandC43d``."""
    name = "".join(part[:1].upper() + part[1:] for part in re.split(r"[^A-Za-z0-9]+", kernel.id) if part)
    return name if name and not name[0].isdigit() else "Kernel" + name


def _safe(text: str) -> str:
    """``text`` fit for a docstring: no backslashes, no quotes that could close it."""
    return str(text).replace("\\", "/").replace('"', "'")


def _py(expr: sp.Expr, used: set) -> str:
    text = code(expr, "python")
    used.update(_MATH.findall(text))
    return _MATH.sub(r"\1", text)


def _branches(var: str, f: Function, used: set, indent: str) -> list[str]:
    """``var`` set piece by piece (0 beyond R, the value before these lines)."""
    lines, keyword = [], "if"
    if f.at_zero is not None:
        lines += [f"{indent}if q <= 0.0:", f"{indent}    {var} = {_py(f.at_zero, used)}"]
        keyword = "elif"
    for hi, expr in f.pieces:
        lines += [f"{indent}{keyword} q < {literal(hi)}:", f"{indent}    {var} = {_py(expr, used)}"]
        keyword = "elif"
    return lines


def _fac(indent: str) -> list[str]:
    return [f"{indent}if self.dim == 1:", f"{indent}    fac = {_FAC[1]}", f"{indent}elif self.dim == 2:",
            f"{indent}    fac = {_FAC[2]}", f"{indent}else:", f"{indent}    fac = {_FAC[3]}"]


def _sign_changes(expr: sp.Expr, lo: float, hi: float) -> list[float]:
    """Points in (lo, hi) where ``expr`` turns from negative to positive (exact roots for a polynomial)."""
    if expr.is_polynomial(q) and not expr.has(sp.Float):
        poly = sp.Poly(expr, q)
        if poly.degree() <= 0:
            return []
        out = []
        for r in sorted(set(poly.real_roots()), key=float):
            x = float(r)
            if lo < x < hi:
                eps = 1e-9 * max(1.0, x)
                f = sp.lambdify(q, expr, "mpmath")
                if f(x - eps) < 0 < f(x + eps):
                    out.append(float(sp.N(r, 30)))
        return out
    f = sp.lambdify(q, expr, "mpmath")
    xs = [lo + (hi - lo) * i / 2000 for i in range(2001)]
    out = []
    with mpmath.workdps(30):
        for a, b in zip(xs[:-1], xs[1:], strict=True):
            try:
                fa, fb = f(mpmath.mpf(a)), f(mpmath.mpf(b))
            except ZeroDivisionError:  # a 0/0 end point (sin(x)/x at q = 0): no sign change is read there
                continue
            if fa < 0 < fb:
                out.append(float(mpmath.findroot(f, (mpmath.mpf(a), mpmath.mpf(b)), solver="anderson")))
    return out


def inflection(kernel: Kernel) -> float | None:
    """The first q in (0, R) where w'' turns from negative to positive (inside a piece or at a knot), else None."""
    d2 = kernel.derivative(2)
    for i, (p, e) in enumerate(zip(kernel.pieces, d2, strict=True)):
        hi = float(p.hi)
        found = _sign_changes(e, float(p.lo), hi)
        if found:
            return found[0]
        if i + 1 < len(d2):
            left = sp.N(sp.limit(e, q, p.hi, "-"), 30)
            right = sp.N(sp.limit(d2[i + 1], q, p.hi, "+"), 30)
            if left < 0 <= right:
                return hi
    return None


def render(kernel: Kernel, header: list[str], name: str = "") -> str:
    """The module's source (deterministic); ``header`` lines become the docstring's head."""
    check(kernel)
    f = functions(kernel)
    c = constants(kernel)
    comp = companions(kernel)
    cls = class_name(kernel)
    name = _safe(name or kernel.name)
    used: set = set()
    w = _branches("w", f["w"], used, "        ")
    dw_kernel = _branches("dw", f["dw"], used, "            ")
    w_h = _branches("w", f["w"], used, "        ")
    dw_h = _branches("dw", f["dw"], used, "        ")
    deltap = inflection(kernel)
    fac = []
    for i, d in enumerate((3, 2, 1)):
        keyword = "if" if i == 0 else "elif"
        s = c.sigma[d]
        fac += [f"        {keyword} dim == {d}:",
                f"            self.fac = {literal(s)}  # {sp.sstr(s)}" if s is not None else
                f"            raise ValueError('{cls}: the shape is not normalisable in {d}D')"]
    fac += ["        else:", f"            raise ValueError('{cls}: dim must be 1, 2 or 3, not %d' % dim)"]
    if deltap is not None:
        delta = [f"        return {literal(deltap)}"]
        delta_doc = "the first inflection point of w (w'' = 0, turning positive)"
    else:
        h = {d: comp.hfact[d] for d in (1, 2, 3)}
        delta = ["        if self.dim == 1:", f"            return {literal(1 / h[1])}", "        elif self.dim == 2:",
                 f"            return {literal(1 / h[2])}", "        else:", f"            return {literal(1 / h[3])}"]
        delta_doc = "w has no inflection point: dx/h = 1/hfact_dim, the resolution of M4 at h/dx = 1.2"
    doc = [f"    {_safe(h)}".rstrip() for h in header]
    imports = f"from math import {', '.join(sorted(used))}" if used else ""
    lines = [f'"""{cls}: {name} as a PySPH kernel class (kernelsym export --format pysph).', "",
             *[line[4:] for line in doc], '"""', "", *([imports, "", ""] if imports else [""]),
             f"class {cls}(object):",
             f'    """{name} [{kernel.id}]: W(r, h) = fac w(r/h) / h^dim on r < radius_scale h."""', "",
             "    def __init__(self, dim=1):",
             f"        self.radius_scale = {literal(c.support)}", "        self.dim = dim", *fac, "",
             "    def get_deltap(self):", f'        """{delta_doc}."""', *delta, "",
             "    def kernel(self, xij=[0., 0, 0], rij=1.0, h=1.0):",
             "        h1 = 1. / h", "        q = rij * h1", *_fac("        "), "", "        w = 0.0", *w, "",
             "        return w * fac", "",
             "    def dwdq(self, rij=1.0, h=1.0):",
             "        h1 = 1. / h", "        q = rij * h1", *_fac("        "), "", "        dw = 0.0",
             "        if rij > 1e-12:", *dw_kernel, "", "        return dw * fac", "",
             "    def gradient(self, xij=[0., 0, 0], rij=1.0, h=1.0, grad=[0, 0, 0]):",
             "        h1 = 1. / h", "        if rij > 1e-12:", "            wdash = self.dwdq(rij, h)",
             "            tmp = wdash * h1 / rij", "        else:", "            tmp = 0.0", "",
             "        grad[0] = tmp * xij[0]", "        grad[1] = tmp * xij[1]",
             "        grad[2] = tmp * xij[2]", "",
             "    def gradient_h(self, xij=[0., 0, 0], rij=1.0, h=1.0):",
             "        h1 = 1. / h", "        q = rij * h1", *_fac("        "), "", "        w = 0.0",
             "        dw = 0.0",
             *w_h, *dw_h, "", "        return -fac * h1 * (dw * q + w * self.dim)"]
    return "\n".join(lines) + "\n"
