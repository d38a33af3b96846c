"""``dispersion-stable=A:B``: no growing mode of the scheme's linear dispersion relation for alpha in [A, B].

The relation is :mod:`kernelsym.numeric.dispersion`'s (1D lattice, gamma = 1.4, k d = pi j / 256,
j = 1..256): the kernel is stable at alpha when omega^2 / (c^2 k^2) >= 0 at every k d (to the round-off
tolerance ``STABLE_TOL``). The requirement asks that on the alpha grid A, A + 0.01, ..., B (B included).
For the search it is the vector of the least ratio at each alpha, from
:func:`~kernelsym.numeric.dispersion.ratio_from_derivatives` fed with the family's generated derivatives
at the current parameters (no kernel module per candidate); the designed kernel is then checked with
:func:`~kernelsym.numeric.dispersion.dispersion` itself, on the same grid.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GAMMA", "LATTICES", "alphas", "check_dispersion", "check_pairing", "dispersion_constraint", "pairing_guard"]

GAMMA = 1.4
STEP = 0.01


def alphas(alpha_range: tuple[float, float]) -> np.ndarray:
    """A, A + 0.01, ..., B (B included), rounded to 12 digits."""
    a, b = alpha_range
    count = int(np.floor((b - a) / STEP + 1e-9))
    values = np.round(a + STEP * np.arange(count + 1), 12)
    return values if abs(values[-1] - b) <= 1e-9 else np.append(values, b)


def dispersion_constraint(code, pieces, support, alpha_range, margin: float = 0.0):
    """x -> the least omega^2/(c^2 k^2) over k at each alpha of the grid, minus ``margin``."""
    from kernelsym.numeric.dispersion import K_D, ratio_from_derivatives

    grid = alphas(alpha_range)
    knots = tuple(float(p.lo) for p in pieces[1:])
    R = float(support)

    def g(x):
        out = np.empty(grid.size)
        for i, a in enumerate(grid):
            res = ratio_from_derivatives(lambda qs: code.dw_array(qs, x), lambda qs: code.d2w_array(qs, x), R,
                                         float(a), 1, K_D, GAMMA, w=lambda qs: code.w_array(qs, x), knots=knots)
            out[i] = res.minimum()[0] - margin  # >= 0: a margin of STABLE_TOL for the check
        return out

    g.size = grid.size
    return g


def check_dispersion(kernel, alpha_range) -> dict:
    """The designed kernel's dispersion relation (1D, gamma 1.4) on the alpha grid: stable at every alpha?"""
    from kernelsym.numeric.dispersion import dispersion

    results = [dispersion(kernel, float(a), 1, GAMMA) for a in alphas(alpha_range)]
    worst = min(results, key=lambda r: r.min_ratio)
    return {"holds": all(r.stable for r in results),
            "check": f"kernelsym dispersion (1D, gamma {GAMMA:g}) at {len(results)} alphas",
            "min_ratio": worst.min_ratio, "alpha_at_min": worst.alpha, "k_d_at_min": worst.k_d_at_min,
            "unstable_alphas": [r.alpha for r in results if not r.stable]}


# --- D = 2, 3 (a design against simulations in D): the zone-wide relation on the lattices of D ------------------
#: the lattices of each dimension the guard asks (issue 19's: square and hex; sc, bcc and fcc)
LATTICES = {2: ("square", "hex"), 3: ("sc", "bcc", "fcc")}


class _Shape:
    """The family at one parameter point as the zone-wide relation reads a numeric kernel: w, w', w'' arrays.

    The family's code is normalised in 1D; the relation omega^2/(c^2 k^2) does not depend on the kernel's
    scale (rho_0 is the summation density of the same kernel: sigma cancels; tested), so no sigma_D is needed.
    """

    def __init__(self, code, x, support: float, knots: tuple, dim: int):
        self.kernel_id = self.name = "design candidate"
        self.dim, self.support, self.knots, self.module_path, self.w = dim, support, knots, "", None
        self.w_array = lambda qs: code.w_array(qs, x)
        self.dw_array = lambda qs: code.dw_array(qs, x)
        self.d2w_array = lambda qs: code.d2w_array(qs, x)


def _pairing(nk, alpha_range, dim: int, decide: str | None) -> dict:
    """Per lattice of ``dim``: the alphas of the grid where the longitudinal branch goes negative (pairs) and
    those where the relation is undefined (a jump of W' at a lattice point, or no neighbour)."""
    from kernelsym.numeric.dispersion import UndefinedRelation, zones

    grid = [float(a) for a in alphas(alpha_range)]
    out = {}
    for lattice in LATTICES[dim]:
        found = zones(nk, grid, dim, lattice, decide=decide)
        out[lattice] = {"pairs": [a for a, z in zip(grid, found, strict=True)
                                  if not isinstance(z, UndefinedRelation) and z.pairs],
                        "undefined": [a for a, z in zip(grid, found, strict=True) if isinstance(z, UndefinedRelation)],
                        "min_ratio": min((z.min_ratio for z in found if not isinstance(z, UndefinedRelation)),
                                         default=None)}
    return out


def pairing_guard(code, pieces, support, alpha_range, dim: int):
    """x -> True when the family at x pairs on no lattice of ``dim`` at any alpha of the grid (and the relation
    is defined there): :func:`kernelsym.numeric.dispersion.zones` with ``decide="pairs"``, the verdict only."""
    knots = tuple(float(p.lo) for p in pieces[1:])

    def holds(x) -> bool:
        found = _pairing(_Shape(code, np.asarray(x, dtype=float), float(support), knots, dim), alpha_range, dim,
                         "pairs")
        return not any(v["pairs"] or v["undefined"] for v in found.values())

    return holds


def check_pairing(kernel, alpha_range, dim: int) -> dict:
    """The designed kernel's zone-wide relation in ``dim`` D on every lattice of LATTICES[dim] (gamma 1.4): does
    it pair anywhere on the alpha grid? A lattice that only shears is not counted (every kernel shears on sc)."""
    from kernelsym.numeric.codegen import numeric

    found = _pairing(numeric(kernel, dim), alpha_range, dim, None)
    count = len(alphas(alpha_range))
    return {"holds": not any(v["pairs"] or v["undefined"] for v in found.values()),
            "check": f"kernelsym dispersion --dim {dim} (whole zone, gamma {GAMMA:g}) on "
                     f"{', '.join(LATTICES[dim])} at {count} alphas: no pairing (the longitudinal branch >= 0) and "
                     "the relation defined; the slow shear of a lattice is not counted",
            "lattices": found}
