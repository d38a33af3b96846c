"""A Fortran module ``kernel`` with Phantom's public interface (a drop-in ``src/main/kernel_*.f90``).

Phantom's conventions: ``q = r/h``, ``q2 = q*q``, both passed; ``wkern`` is the shape w(q) as stored and
``grkern`` = dw/dq, with W = cnormk wkern / h^3 (``cnormk`` = sigma_3); ``potensoft``, ``fsoft`` and
``dphidh`` are the softening potential, force and dphi/dh of :mod:`kernelsym.analysis.companions` (units
1/h, 1/h^2, 1/h^2 with G m = 1); ``gsoft`` = q dfsoft/dq - fsoft; ``wkern_drag`` = q^2 w(q) with
W_drag = cnormk_drag wkern_drag / h^3 (Laibe & Price 2012); ``hfact_default`` is the 3D h/dx matching the
M4 spline at 1.2, rounded to one decimal; ``av_factor`` the Monaghan (1997) / Monaghan & Gingold (1983)
dissipation ratio. Free-form, lines of at most 132 columns, compiled with ``-fdefault-real-8``.
"""

from __future__ import annotations

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.export.forms import Function, constants, functions
from kernelsym.export.printers import code, literal, wrap_fortran
from kernelsym.kernel import Kernel

SUFFIX = ".f90"


def _over_pi(value: sp.Expr) -> str:
    """``a/(b*pi)`` as Phantom writes it when value = a/(b pi) with integers a, b; else a literal."""
    ratio = sp.nsimplify(value * sp.pi) if value.is_number and not value.has(sp.Float) else None
    if ratio is not None and ratio.is_Rational and (value * sp.pi - ratio).equals(0):
        a, b = ratio.p, ratio.q
        return f"{a}./pi" if b == 1 else f"{a}./({b}.*pi)"
    return literal(value)


def _short(value: sp.Expr) -> str:
    """A rational as Phantom writes it (``124./105.``), else a literal."""
    if value.is_Rational and not value.is_Integer and value.q < 10**6:
        return f"{value.p}./{value.q}."
    return literal(value)


def _branches(outputs: list[tuple[str, Function]], indent: str = " ") -> list[str]:
    """if/elseif/else over the pieces, assigning each output variable (beyond R: the point-mass values)."""
    first = outputs[0][1]
    lines = []
    zero = [(var, f.at_zero) for var, f in outputs if f.at_zero is not None]
    if zero:
        lines.append(f"{indent}if (q <= 0.) then")
        for var, f in outputs:
            value = f.at_zero if f.at_zero is not None else f.pieces[0][1].subs("q", 0)
            lines += wrap_fortran(f"{indent}   {var} = {code(value, 'fortran')}")
    n = len(first.pieces)
    for i in range(n):
        hi = first.pieces[i][0]
        last = i == n - 1 and first.beyond is None
        if last:
            head = f"{indent}else" if (i or zero) else None
        else:
            keyword = "elseif" if (i or zero) else "if"
            head = f"{indent}{keyword} (q < {literal(hi)}) then"
        if head:
            lines.append(head)
        pad = indent + ("   " if head else "")
        for var, f in outputs:
            lines += wrap_fortran(f"{pad}{var} = {code(f.pieces[i][1], 'fortran')}")
    if first.beyond is not None:
        lines.append(f"{indent}else")
        for var, f in outputs:
            lines += wrap_fortran(f"{indent}   {var} = {code(f.beyond, 'fortran')}")
    if n > 1 or first.beyond is not None or zero:
        lines.append(f"{indent}endif")
    return lines


def _subroutine(name: str, outputs: list[tuple[str, Function]], comment: str) -> list[str]:
    out = ",".join(var for var, _ in outputs)
    return ["!" + "-" * 42, f"! {comment}", "!" + "-" * 42, f"pure subroutine {name}(q2,q,{out})",
            " real, intent(in)  :: q2,q", f" real, intent(out) :: {out}", "",
            *_branches(outputs), "", f"end subroutine {name}", ""]


def _function(name: str, f: Function, comment: str) -> list[str]:
    return ["!" + "-" * 42, f"! {comment}", "!" + "-" * 42, f"pure elemental real function {name}(q2,q)",
            " real, intent(in) :: q2,q", "", *_branches([(name, f)]), "", f"end function {name}", ""]


def _comment(text: str) -> str:
    return " ".join(str(text).split())


def render(kernel: Kernel, header: list[str]) -> str:
    """The module's source (deterministic); ``header`` lines become the leading comment block.

    Raises
    ------
    KernelError
        For infinite support (Phantom needs ``radkern``), or when the kernel cannot be exported.
    """
    if not kernel.compact:
        raise KernelError(f"kernel {kernel.id!r} has infinite support: a Phantom module needs a finite radkern "
                          "(export it with --format c or python, or truncate it with --expr ... --support R)")
    f = functions(kernel)
    c = constants(kernel)
    # ASCII only: Fortran counts a character literal's length in bytes
    name = _comment(kernel.name).encode("ascii", "replace").decode().replace("'", "")[:60] or kernel.id
    if c.sigma_drag is None or c.viscosity_factor is None or c.hfact3 is None:
        raise KernelError(f"kernel {kernel.id!r}: {next(iter(constants_reasons(kernel)), 'a constant is undefined')}")
    params = [
        f" character(len={len(name)}), public :: kernelname = '{name}'",
        f" real, parameter, public  :: radkern  = {literal(c.support)}",
        f" real, parameter, public  :: radkern2 = {literal(c.support**2)}",
        f" real, parameter, public  :: cnormk = {_over_pi(c.sigma[3])}",
        f" real, parameter, public  :: wab0 = {literal(c.w0)}, gradh0 = -3.*wab0",
        f" real, parameter, public  :: dphidh0 = {_short(c.dphidh0)}",
        f" real, parameter, public  :: cnormk_drag = {_over_pi(c.sigma_drag)}",
        f" real, parameter, public  :: hfact_default = {round(float(c.hfact3), 1)!r}",
        f" real, parameter, public  :: av_factor = {_short(c.viscosity_factor)}",
    ]
    lines = ["module kernel", "!", *[f"! {_comment(h)}" if h else "!" for h in header], "!",
             "! :Dependencies: physcon", "!", " use physcon, only:pi", " implicit none", *params, "", "contains", "",
             *_subroutine("get_kernel", [("wkern", f["w"]), ("grkern", f["dw"])],
                          "the kernel shape w(q) and its derivative dw/dq"),
             *_function("wkern", f["w"], "the kernel shape w(q)"),
             *_function("grkern", f["dw"], "dw/dq"),
             *_subroutine("get_kernel_grav1", [("wkern", f["w"]), ("grkern", f["dw"]), ("dphidh", f["dphidh"])],
                          "w, dw/dq and dphi/dh = -phi - q dphi/dq of the softened potential"),
             *_subroutine("kernel_softening", [("potensoft", f["phi"]), ("fsoft", f["force"])],
                          "softened potential phi(q) and force fsoft = dphi/dq (-1/q, 1/q^2 beyond radkern)"),
             *_subroutine("kernel_grad_soft", [("gsoft", f["gsoft"])], "gsoft = q dfsoft/dq - fsoft"),
             *_function("wkern_drag", f["drag"], "double-humped kernel q^2 w(q) for drag forces"),
             "end module kernel"]
    too_long = [line for line in lines if len(line) > 132]
    if too_long:
        raise KernelError(f"a generated line is longer than 132 columns: {too_long[0][:60]}...")
    return "\n".join(lines) + "\n"


def constants_reasons(kernel: Kernel) -> list[str]:
    from kernelsym.analysis.companions import companions

    r = companions(kernel).reasons
    return [r[k] for k in ("sigma_drag", "viscosity_factor", "hfact_3") if k in r]
