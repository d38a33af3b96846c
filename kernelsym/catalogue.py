"""The kernel catalogue: the paper's Table 1 as printed, and a few kernels users ask for.

Table 1 kernels carry the paper's 1D constant in w (so sigma_1 = 1); the extra kernels
are entered as their bare shapes from the literature, and sigma_d is derived. The extras end with the sinc
kernels S_3, S_5, S_7 of Cabezon, Garcia-Senz & Relano (2008) (:func:`sinc`).
Decimals of the paper are entered as the exact fractions they denote (0.5 = 1/2,
1.25 = 5/4).
"""

from __future__ import annotations

import difflib
import math
from functools import cache

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

R = sp.Rational
PAPER = "Table 1 of 'On criteria for SPH kernels in stable field'"


def _pw(*branches) -> sp.Piecewise:
    """A Piecewise in q from (expr, upper knot) pairs; zero beyond the last knot."""
    return sp.Piecewise(*((e, q < k) for e, k in branches), (0, True))


def _wendland(poly, power) -> sp.Expr:
    """Wendland's form (1 - q/2)^power * poly on support 2h."""
    return _pw(((1 - q / 2) ** power * poly, 2))


TABLE1 = (
    Kernel("gaussian", "Gaussian", sp.exp(-q**2) / sp.sqrt(sp.pi), sp.oo, 1,
           (PAPER, "Gingold & Monaghan (1977), MNRAS 181, 375")),
    Kernel("b-spline", "B-spline", _pw((R(2, 3) - q**2 + R(1, 2) * q**3, 1), ((2 - q)**3 / 6, 2)), 2, 2,
           (PAPER, "Monaghan & Lattanzio (1985), A&A 149, 135")),
    Kernel("double-b-spline", "Double B-spline",
           _pw((2 * q**2 - 3 * q**4 + R(3, 2) * q**5, 1), (q**2 * (2 - q)**3 / 2, 2)), 2, 3, (PAPER,)),
    Kernel("q-spline", "Q-spline",
           _pw((((3 - q)**5 - 6 * (2 - q)**5 + 15 * (1 - q)**5) / 120, 1),
               (((3 - q)**5 - 6 * (2 - q)**5) / 120, 2), ((3 - q)**5 / 120, 3)), 3, 4,
           (PAPER, "Morris (1996), PhD thesis, Monash University")),
    Kernel("quadric-1", "Quadric 1", _pw((3 * (2 - q)**2 / 16, 2)), 2, 5, (PAPER,)),
    Kernel("quadric-2", "Quadric 2", _pw((3 * (4 - q**2) / 32, 2)), 2, 6, (PAPER,)),
    Kernel("thrice", "Thrice", _pw(((2 - q)**2 * (q + 1) / 8, 2)), 2, 7, (PAPER,)),
    Kernel("quartic", "Quartic", _pw((5 * (2 - q)**3 * (3 * q + 2) / 128, 2)), 2, 8, (PAPER,)),
    Kernel("cosine", "Cosine",
           _pw((3 * sp.pi**2 / (8 * (sp.pi**2 + 3)) * (1 - q**2 / 4) * (1 + sp.cos(sp.pi * q / 2)), 2)), 2, 9,
           (PAPER, "Fulk & Quinn (1996), J. Comput. Phys. 126, 165")),
    Kernel("inverse-x-2", "1/X, 2", _pw((1 / (sp.log(4) - R(5, 4)) * (1 / (2 + q) + (q - 6) / 16), 2)), 2, 10,
           (PAPER,)),
)

EXTRA = (
    Kernel("m5-quartic-spline", "M5 quartic spline",
           _pw(((R(5, 2) - q)**4 - 5 * (R(3, 2) - q)**4 + 10 * (R(1, 2) - q)**4, R(1, 2)),
               ((R(5, 2) - q)**4 - 5 * (R(3, 2) - q)**4, R(3, 2)), ((R(5, 2) - q)**4, R(5, 2))), R(5, 2),
           references=("Schoenberg (1946), Q. Appl. Math. 4, 45", "Price (2012), J. Comput. Phys. 231, 759")),
    Kernel("wendland-c2-1d", "Wendland C2 (1D)", _wendland(R(3, 2) * q + 1, 3), 2,
           references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("wendland-c4-1d", "Wendland C4 (1D)", _wendland(2 * q**2 + R(5, 2) * q + 1, 5), 2,
           references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("wendland-c6-1d", "Wendland C6 (1D)", _wendland(R(21, 8) * q**3 + R(19, 4) * q**2 + R(7, 2) * q + 1, 7),
           2, references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("wendland-c2-3d", "Wendland C2 (3D)", _wendland(2 * q + 1, 4), 2,
           references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("wendland-c4-3d", "Wendland C4 (3D)", _wendland(R(35, 12) * q**2 + 3 * q + 1, 6), 2,
           references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("wendland-c6-3d", "Wendland C6 (3D)", _wendland(4 * q**3 + R(25, 4) * q**2 + 4 * q + 1, 8), 2,
           references=("Wendland (1995), Adv. Comput. Math. 4, 389", "Dehnen & Aly (2012), MNRAS 425, 1068")),
    Kernel("super-gaussian", "Super-Gaussian (1D)", (R(3, 2) - q**2) * sp.exp(-q**2) / sp.sqrt(sp.pi), sp.oo,
           references=("Monaghan (1992), Annu. Rev. Astron. Astrophys. 30, 543", "Gingold & Monaghan (1982)")),
)

#: the defining paper last: ``kernelsym list`` shows a row's last reference
SINC_REFERENCES = ("Cabezon & Garcia-Senz (2023), arXiv:2307.10925",
                   "Cabezon, Garcia-Senz & Relano (2008), J. Comput. Phys. 227, 8523")
#: the sinc kernels entered as catalogue rows (:func:`sinc` builds any 1 <= n <= 16)
SINC_ROWS = (3, 5, 7)


def sinc(n: int) -> Kernel:
    """The sinc kernel S_n of Cabezon, Garcia-Senz & Relano (2008): w = sinc^n(pi q / 2) on [0, 2).

    .. math:: w(q) = \\left[\\frac{\\sin(\\pi q / 2)}{\\pi q / 2}\\right]^n, \\quad 0 \\le q < 2,

    the paper's convention: v = q = r/h, support 2h, W = B_n S_n(pi v / 2) / h^d, so w(0) = 1 and their B_n is
    sigma_d, derived here exactly in Si and Ci (:mod:`kernelsym.analysis.trig`). w is analytic and even at
    q = 0 and ~ (2 - q)^n at the edge, so the kernel is C^(n-1); n is the exponent they vary to trade
    smoothness (and neighbour number) against width. n = 3, 5, 7 are catalogue rows (:data:`SINC_ROWS`).
    """
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= 16:
        raise KernelError(f"sinc kernel exponent n = {n!r}: give an integer 1 <= n <= 16")
    x = sp.pi * q / 2
    return Kernel(f"sinc-{n}", f"Sinc S{n}", _pw(((sp.sin(x) / x) ** n, 2)), 2, references=SINC_REFERENCES)


EXTRA += tuple(sinc(n) for n in SINC_ROWS)

CATALOGUE = TABLE1 + EXTRA
_BY_ID = {k.id: k for k in CATALOGUE}
assert len(_BY_ID) == len(CATALOGUE), "kernel ids must be unique"

#: other names of catalogue kernels, resolved by :func:`get` (not rows of their own: a second entry would be
#: analysed, exported and reported twice, and :func:`identities` would pair each with its alias).
#:
#: - The paper's Q-spline *is* Schoenberg's M6 quintic B-spline on support 3h, exactly as Phantom
#:   (``kernel_quintic.f90``, radkern = 3) uses it; SWIFT's and GADGET-4's quintic spline is the same function
#:   scaled to their support H (q = r/H): w = [(3 - q)^5 - 6 (2 - q)^5 + 15 (1 - q)^5] / 120,
#:   sigma_d = 1, 420 / (239 pi), 1 / pi (Price 2012, J. Comput. Phys. 231, 759, Table 1, with the /120 of the
#:   paper's w absorbed).
#: - Wendland's functions phi_{l,k} with l = floor(d/2) + k + 1 are the same for d = 2 and d = 3, so the 2D
#:   Wendland C2, C4 and C6 kernels are the 3D ones as functions (Dehnen & Aly 2012, MNRAS 425, 1068, Table 1
#:   lists them once for "2D & 3D"); only sigma_d differs, and the analysis derives it per dimension.
ALIASES = {
    "m6": "q-spline", "m6-quintic-spline": "q-spline", "quintic-spline": "q-spline",
    "m4": "b-spline", "cubic-spline": "b-spline", "m5": "m5-quartic-spline",
    "wendland-c2-2d": "wendland-c2-3d", "wendland-c4-2d": "wendland-c4-3d", "wendland-c6-2d": "wendland-c6-3d",
}
assert not set(ALIASES) & set(_BY_ID) and set(ALIASES.values()) <= set(_BY_ID)

def proportional(a: Kernel, b: Kernel) -> sp.Expr | None:
    """The constant c with w_a = c w_b on [0, R) when there is one, else None.

    Two kernels that differ only by a constant factor are the same kernel after normalisation, in every
    dimension (sigma_d absorbs c). Decided exactly: the same support, then on each interval between the
    union of both kernels' knots the pieces' difference w_a - c w_b cancels to zero, with c taken at an
    interior rational point.
    """
    if sp.simplify(a.support - b.support) != 0:
        return None
    knots = sorted({sp.Integer(0), a.support, *a.knots, *b.knots}, key=lambda k: float(k) if k != sp.oo else math.inf)

    def piece(k: Kernel, x):
        return next(p.expr for p in k.pieces if bool(p.lo <= x) and (p.hi == sp.oo or bool(x < p.hi)))

    spans = [(lo, hi) for lo, hi in zip(knots[:-1], knots[1:], strict=True)]
    points = [lo + (hi - lo) * f if hi != sp.oo else lo + 4 * f for lo, hi in spans for f in (sp.Rational(1, 3),
                                                                                            sp.Rational(3, 4))]
    ratios = []
    for x in points:  # a cheap numeric test first: most pairs differ at the first point
        wa, wb = (float(piece(k, x).subs(q, x)) for k in (a, b))
        if wb == 0 or wa == 0:
            return None
        ratios.append(wa / wb)
        if abs(ratios[-1] - ratios[0]) > 1e-12 * abs(ratios[0]):
            return None
    x = points[0]
    c = sp.nsimplify(piece(a, x).subs(q, x) / piece(b, x).subs(q, x))
    for lo, hi in spans:
        x = lo + 1 if hi == sp.oo else (lo + hi) / 2
        if sp.expand(piece(a, x) - c * piece(b, x)) != 0 and sp.simplify(piece(a, x) - c * piece(b, x)) != 0:
            return None
    return c


@cache
def identities() -> tuple[tuple[str, str, sp.Expr], ...]:
    """Catalogue kernels that are the same function after normalisation: (id, id of the same kernel, c = w/w').

    The paper's Quartic, 5 (2 - q)^3 (3q + 2) / 128, is exactly Wendland's C2 kernel in 1D, (1 - q/2)^3 (3q/2 + 1),
    times 5/8 (its sigma_1): (id "quartic", "wendland-c2-1d", 5/8).
    """
    out = []
    for i, a in enumerate(CATALOGUE):
        for b in CATALOGUE[i + 1:]:
            if a.compact == b.compact and len(a.pieces) == len(b.pieces):
                c = proportional(a, b)
                if c is not None:
                    out.append((a.id, b.id, c))
    return tuple(out)


def same_as(kernel_id: str) -> list[str]:
    """The ids of the catalogue kernels that equal ``kernel_id``'s after normalisation."""
    return [b if a == kernel_id else a for a, b, _ in identities() if kernel_id in (a, b)]


def get(kernel_id: str) -> Kernel:
    """The catalogue kernel with this id or alias (:data:`ALIASES`); a KernelError naming close ids otherwise."""
    try:
        return _BY_ID[ALIASES.get(kernel_id, kernel_id)]
    except KeyError:
        close = difflib.get_close_matches(kernel_id, [*_BY_ID, *ALIASES], n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise KernelError(f"unknown kernel {kernel_id!r}{hint}: 'kernelsym list' shows the ids") from None


def ids() -> tuple[str, ...]:
    """All catalogue ids: Table 1 in the paper's order, then the extras."""
    return tuple(_BY_ID)
