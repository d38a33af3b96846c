"""The designed kernel: exact values, exact normalisation, every requirement checked, plain data.

The optimised parameters are written as decimals of 12 significant digits (exact rationals from
then on), the parameters fixed by the equations as the exact values their expressions take there,
and the kernel is normalised exactly (sigma_1). The objective reported is then *recomputed* on that
kernel by :func:`kernelsym.numeric.criteria.criteria` (what ``kernelsym criteria`` runs), so the two
agree by construction; the search's own value at the rounded point (the family's generated code)
is reported beside it. Each requirement is checked on the kernel by the exact analysis: criterion 2
and the moment from :func:`kernelsym.analysis.analyse`, continuity from its knots, positivity from
:func:`kernelsym.analysis.positivity`, the Fourier sign from
:func:`kernelsym.analysis.fourier.fourier_sign`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from kernelsym.errors import KernelError

if TYPE_CHECKING:  # annotations only: run.py builds a Design and imports this module
    from kernelsym.design.constraints import Requirement
    from kernelsym.design.family import Family
    from kernelsym.design.search import SearchResult
    from kernelsym.design.solve import Branch
    from kernelsym.kernel import Kernel

__all__ = ["DIGITS", "Design", "finish", "kernel_file", "provenance", "text", "to_json"]

DIGITS = 12  # significant digits of the optimised parameters in the kernel file


@dataclass
class Design:
    """The result of :func:`kernelsym.design.design` (plain data apart from the kernels; see :func:`to_json`)."""

    family: Family
    requirements: tuple[Requirement, ...]
    bounds: dict
    objective_name: str
    step: float
    branch: Branch
    branches: int
    equations: dict
    values: dict  # symbol -> exact value written
    search: SearchResult
    objective_search: float
    margin: float
    kernel: Kernel  # normalised, with provenance
    bare: Kernel
    evaluations: int
    evaluation_seconds: float
    compile_seconds: float
    checks: list = field(default_factory=list)
    degenerate: dict = field(default_factory=dict)  # reason -> objective evaluations found degenerate
    objective: float = math.nan
    l1: float = math.nan
    l2: float = math.nan
    dynamics: dict | None = None  # simulation objectives: kernelsym.design.simdesign (spread, compare, settings)


def _rounded(x: float) -> sp.Rational:
    return sp.Rational(f"{x:.{DIGITS}g}")


def _decimal(r: sp.Rational) -> sp.Expr:
    """A rational with a long finite decimal expansion as a Float of exactly those digits, else itself."""
    den, twos, fives = int(r.q), 0, 0
    while den % 2 == 0:
        den, twos = den // 2, twos + 1
    while den % 5 == 0:
        den, fives = den // 5, fives + 1
    if den != 1 or r.q < 1000:
        return r
    places = max(twos, fives)
    digits = str(abs(int(r.p)) * 10**places // int(r.q)).rjust(places + 1, "0")
    body = f"{'-' if r < 0 else ''}{digits[:-places]}.{digits[-places:]}"
    return sp.Float(body, len(digits.lstrip("0")) or 1)


def text(expr: sp.Expr) -> str:
    """``expr`` printed for a kernel file: exact, with long finite decimals as decimals (0.806017526132, not
    201504381533/250000000000); :func:`kernelsym.parse.parse_expression` reads it back to the same value."""
    return sp.sstr(expr.xreplace({r: _decimal(r) for r in expr.atoms(sp.Rational)}))


def _values(fam, cand) -> dict:
    """symbol -> exact value: free ones rounded, fixed ones from their expressions."""
    free = {s: _rounded(float(x)) for s, x in zip(cand.free, cand.result.x, strict=True)}
    if free and not math.isfinite(cand.problem.objective(np.array([float(v) for v in free.values()]))):
        # rounding moved the optimum onto a degenerate value (a pole just inside the support): keep the search's
        # own floats, exactly (they were evaluated)
        free = {s: sp.Rational(float(x)) for s, x in zip(cand.free, cand.result.x, strict=True)}
    values = dict(free)
    for s, expr in cand.branch.fixed.items():
        values[s] = sp.expand(expr.subs(free))  # exact: the rounded values are rationals
    return {s: values[s] for s in fam.params}


def _check(req, analysis, kernel) -> dict:
    """Whether ``req`` holds for the designed kernel, by the exact analysis."""
    from kernelsym.analysis import is_zero
    from kernelsym.analysis.fourier import fourier_sign

    if req.key == "normalised":
        return {"holds": analysis.moments[0] == 1, "check": "exact: sigma_1 applied, the integral of W is 1",
                "sigma_1": str(analysis.sigma(1))}
    if req.key == "criterion2":
        return {"holds": bool(analysis.criterion2), "check": "exact: dW/dq(0+)", "value": str(analysis.dwdq_at_0)}
    if req.key == "moment2":
        return {"holds": bool(is_zero(analysis.variance)), "check": "exact: second moment",
                "value": str(analysis.variance), "error_order": analysis.error_order}
    if req.key == "continuity":
        knots = [k for k in analysis.knots if k.kind != "origin"]
        holds = all(k.jump_order is None or k.jump_order > req.order for k in knots)
        return {"holds": holds, "check": "exact: first derivative that jumps at each knot and the edge",
                "knots": [{"q": str(k.q), "kind": k.kind, "jump_order": k.jump_order} for k in knots]}
    if req.key == "positive":
        v = analysis.positive
        return {"holds": bool(v.holds), "check": "numeric grid" if v.numeric else "exact: zeros of each piece",
                "counterexample": None if v.counterexample is None else float(v.counterexample)}
    if req.key == "fourier-nonnegative":
        sign = fourier_sign(kernel, req.dim)
        return {"holds": bool(sign["nonnegative"]), "check": f"quadrature of the {req.dim}D transform (tol 1e-12)",
                "min": sign["min"], "k_min": sign["k_min"], "k_max": sign["k_max"]}
    if req.key == "dispersion-stable":
        from kernelsym.design.stability import check_dispersion, check_pairing

        return check_pairing(kernel, req.alpha, req.dim) if req.dim in (2, 3) else check_dispersion(kernel, req.alpha)
    raise KernelError(f"no check for {req.name}")


def provenance(fam, reqs, bounds, objective_name, g, cand, values, objective: float) -> tuple[tuple[str, str], ...]:
    """How the kernel was designed, as (key, text) pairs for the kernel file's [design] table and the report."""
    parts = []
    for s in fam.params:
        if s in cand.branch.fixed:
            by = " and ".join(cand.branch.fixed_by.get(s, [])) or "the equations"
            expr = cand.branch.fixed[s]
            how = f"fixed by {by}" + (f" as {sp.sstr(expr)}" if expr.free_symbols else "")
            parts.append(f"{s} = {text(values[s])} ({how})")
        else:
            lo, hi = bounds[s]
            edge = ", at a bound" if _at_bound(values[s], (lo, hi)) else ""
            parts.append(f"{s} = {text(values[s])} (optimised in [{lo}, {hi}]{edge})")
    grid_text = "the paper's grid" if abs(g.step - 0.01) < 1e-15 else f"a grid of step {g.step:g}"
    return (
        ("method", "kernelsym design"),
        ("family", f"w(q) = {fam.text} on [0, {fam.support})"),
        ("parameters", "; ".join(parts)),
        ("constraints", ", ".join(r.name for r in reqs)),
        ("objective", f"{objective_name} = {objective:.6e} on {grid_text} (u/d in [0, 0.5], alpha in [0.8, 1.5])"),
        ("search", f"{cand.result.method}; {cand.result.agreed} of {cand.result.starts} starts agreed"
                   + (f"; searched again with a floor {cand.margin:g} on the sampled inequalities to pass the exact "
                      "check" if cand.margin else "")),
    )


def finish(fam, reqs, bounds, objective_name, g, cand, branches, groups, name, objective_fn) -> Design:
    """The exact kernel at the search's optimum, its criteria and its checks."""
    from kernelsym.analysis import analyse, normalised
    from kernelsym.numeric.criteria import criteria

    values = _values(fam, cand)
    label = name or "designed kernel"
    bare = fam.kernel(values, label)
    crit = criteria(normalised(bare, 1), g)
    objective = float(objective_fn(crit.l1, crit.l2))
    prov = provenance(fam, reqs, bounds, objective_name, g, cand, values, objective)
    bare = fam.kernel(values, label, provenance=prov)
    kernel = normalised(bare, 1)
    analysis = analyse(kernel)
    checks = [{"name": r.name, "kind": r.kind, **_check(r, analysis, kernel)} for r in reqs]
    at_rounded = cand.problem.objective(np.array([float(values[s]) for s in cand.free]))
    return Design(
        family=fam, requirements=reqs, bounds=bounds, objective_name=objective_name, step=g.step,
        branch=cand.branch, branches=branches, equations=groups, values=values, search=cand.result,
        objective_search=float(at_rounded), margin=cand.margin,
        kernel=kernel, bare=bare, evaluations=cand.counter["n"], evaluation_seconds=cand.counter["seconds"],
        compile_seconds=cand.compile_seconds, checks=checks, objective=objective, l1=crit.l1, l2=crit.l2,
    )


def _value(v) -> float:
    return float(sp.N(v, 30))


def _at_bound(value, bounds) -> bool:
    """The optimum sits on a bound (to 1e-9 of the width): the bounds, not the family, limited it."""
    lo, hi = (float(b) for b in bounds)
    return min(abs(float(value) - lo), abs(hi - float(value))) <= 1e-9 * (hi - lo)


def params_json(d: Design) -> dict:
    out = {}
    for s in d.family.params:
        entry = {"value": _value(d.values[s]), "written": text(d.values[s]),
                 "bounds": None if s not in d.bounds else [str(b) for b in d.bounds[s]]}
        if s in d.branch.fixed:
            expr = d.branch.fixed[s]
            entry.update({"exact": None if expr.free_symbols else sp.sstr(expr),
                          "role": "dependent" if expr.free_symbols else "fixed",
                          "expression": sp.sstr(expr), "fixed_by": d.branch.fixed_by.get(s, [])})
        else:
            entry.update({"exact": None, "role": "optimised", "expression": None, "fixed_by": [],
                          "at_bound": _at_bound(d.values[s], d.bounds[s])})
        out[s.name] = entry
    return out


def to_json(d: Design) -> dict:
    """The design as plain data (pinned keys: params, objective, objective_name, constraints, evaluations;
    the CLI adds ``kernel``, the analyse JSON of the designed kernel)."""
    rate = d.evaluations / d.evaluation_seconds if d.evaluation_seconds > 0 else None
    return {
        "family": d.family.text, "support": str(d.family.support), "declared": list(d.family.names),
        "params": params_json(d),
        "objective": d.objective, "objective_name": d.objective_name,
        "objective_search": d.objective_search,
        "l1": d.l1, "l2": d.l2,
        "grid": {"step": d.step, "u_range": [0.0, 0.5], "alpha_range": [0.8, 1.5], "dim": 1},
        "constraints": d.checks,
        "equations": {name: [{"equation": f"{sp.sstr(e)} = 0", "meaning": label} for label, e in eqs]
                      for name, eqs in d.equations.items()},
        "branches": d.branches,
        "optimised": [s.name for s in d.branch.free],
        "nothing_to_optimise": not d.branch.free,
        "search": {"method": d.search.method, "scan_points": d.search.scan_points,
                   "feasible_points": d.search.feasible_points, "starts": d.search.starts,
                   "agreed": d.search.agreed, "margin": d.margin,
                   "digits": DIGITS, "degenerate": dict(d.degenerate)},
        "evaluations": d.evaluations, "evaluations_per_second": rate,
        "evaluation_seconds": d.evaluation_seconds, "compile_seconds": d.compile_seconds,
        **_dynamics_json(d),
    }


def _dynamics_json(d: Design) -> dict:
    """The simulation objectives' keys (pinned: objective_spread, compare; ``evaluations`` counts the candidates
    simulated), or nothing for a lattice design."""
    if d.dynamics is None:
        return {}
    dyn = d.dynamics
    return {"objective_spread": dyn["objective_spread"], "compare": dyn["compare"],
            "simulations": dyn["simulations"], "dynamics": dyn}


def kernel_file(d: Design) -> str:
    """The TOML kernel file of the designed kernel (bare w with exact values, ``normalise = true``, [design])."""
    from kernelsym.kernelfile import dumps

    return dumps(d.bare.name, str(d.family.support), text(d.bare.w), normalise=True, id=d.bare.id,
                 design=d.bare.provenance)
