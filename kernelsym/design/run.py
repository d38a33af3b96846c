"""One design run: family -> exact equations -> compiled family -> global search -> exact kernel, checked.

See :mod:`kernelsym.design` for the steps. :func:`design` is pure (it returns a :class:`Design`;
the CLI writes the kernel file and prints).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import sympy as sp

from kernelsym.design.constraints import equations, integral, parse_requirements
from kernelsym.design.family import Family, family
from kernelsym.design.inequalities import bound_constraint, fourier_constraint, positive_constraint
from kernelsym.design.result import Design, finish
from kernelsym.design.search import Problem, SearchResult, search
from kernelsym.design.solve import Branch, solve_equations
from kernelsym.errors import KernelError
from kernelsym.parse import parse_expression
from kernelsym.symbols import parameter, q

__all__ = ["Design", "design", "parse_bounds", "parse_objective"]

MARGINS = (0.0, 1e-10, 1e-8, 1e-6, 1e-4)  # floors tried on sampled inequalities until the exact check passes
def parse_bounds(text: str | None, fam: Family) -> dict:
    """``a=LO:HI,b=LO:HI`` -> {symbol: (lo, hi)} with exact bounds, LO < HI, every name declared."""
    out = {}
    if not text:
        return out
    for part in text.split(","):
        if not part.strip():
            continue
        name, eq, rng = part.partition("=")
        name = name.strip()
        lo_text, colon, hi_text = rng.partition(":")
        if not eq or not colon:
            raise KernelError(f"--bounds '{part.strip()}': write NAME=LO:HI, e.g. --bounds b=-1:1")
        if name not in fam.names:
            raise KernelError(f"--bounds names '{name}', which is not a declared parameter ({', '.join(fam.names)})")
        try:
            lo, hi = (parse_expression(t) for t in (lo_text, hi_text))
        except KernelError as exc:
            raise KernelError(f"--bounds '{part.strip()}': {exc}") from None
        if lo.free_symbols or hi.free_symbols or not (lo.is_real and hi.is_real):
            raise KernelError(f"--bounds '{part.strip()}': LO and HI must be numbers")
        if bool(lo >= hi):
            raise KernelError(f"--bounds '{part.strip()}': LO = {lo} is not below HI = {hi}; give LO < HI")
        symbol = parameter(name)
        if symbol in out:
            raise KernelError(f"--bounds gives '{name}' twice")
        out[symbol] = (lo, hi)
    return out


def parse_objective(text: str):
    """The objective as (name, callable(l1, l2)): ``l1``, ``l2``, ``l1+l2`` or any expression in l1 and l2."""
    text = (text or "l1").strip()
    expr = parse_expression(text, ("l1", "l2"))
    l1, l2 = parameter("l1"), parameter("l2")
    if q in expr.free_symbols or not expr.free_symbols & {l1, l2}:
        raise KernelError(f"--objective '{text}' must be an expression in l1 and l2 (e.g. l1, l2, l1+l2, l1+0.1*l2)")
    return " ".join(text.split()), sp.lambdify((l1, l2), expr, modules="math")


def _normalisation(pieces, free) -> sp.Expr:
    """I = 2 sum of \\int w dq over the pieces (Eq. 1, 1D), exact."""
    return sp.expand(2 * integral(pieces, sp.Integer(1), "the normalisation (Eq. 1, needed in closed form)"))


def _check_normalisation(integral: sp.Expr, free, bounds, points) -> None:
    """The normalisation may not vanish anywhere in the bounds (W = w / I would blow up)."""
    if integral == 0:
        raise KernelError("infeasible constraints: they force the normalisation integral of w to vanish "
                          "for every parameter value")
    if not free:
        return
    if len(free) == 1 and integral.is_polynomial(free[0]):
        (s,) = free
        lo, hi = bounds[s]
        roots = [r for r in sp.Poly(integral, s).real_roots() if bool(r >= lo) and bool(r <= hi)]
        if roots:
            raise KernelError(f"the normalisation integral {integral} vanishes at {s} = {roots[0]} inside the "
                              f"bounds [{lo}, {hi}]: narrow the bounds to exclude it")
        return
    f = sp.lambdify([free], integral, modules="math")
    values = np.array([f(x) for x in points])
    if np.any(np.sign(values) != np.sign(values[0])) or np.any(values == 0):
        at = points[int(np.argmin(np.abs(values)))]
        where = ", ".join(f"{s} = {v:.6g}" for s, v in zip(free, at, strict=True))
        raise KernelError(f"the normalisation integral {integral} changes sign inside the bounds (near {where}): "
                          "narrow the bounds")


@dataclass
class _Candidate:
    branch: Branch
    result: SearchResult
    margin: float
    code: object
    problem: Problem
    free: tuple
    counter: dict
    compile_seconds: float


def _reduced(fam: Family, branch: Branch):
    """The pieces with the fixed parameters substituted, and their exact normalisation integral."""
    pieces = tuple(p.__class__(p.lo, p.hi, sp.expand(p.expr.subs(branch.fixed))) for p in fam.pieces)
    return pieces, _normalisation(pieces, branch.free)


def _problem(fam: Family, branch: Branch, bounds: dict, reqs, objective, g, margin: float, counter: dict):
    """The compiled family of one branch and its search :class:`Problem`."""
    from kernelsym.numeric.familygen import numeric_family

    free = branch.free
    pieces, integral = _reduced(fam, branch)
    started = time.perf_counter()
    code = numeric_family(fam.text, [(p.lo, p.hi, p.expr) for p in pieces], free, fam.support, integral)
    s, alpha = np.ascontiguousarray(g.s), np.ascontiguousarray(g.alpha)
    reach = float(fam.support) * alpha
    x0 = np.array([float((bounds[v][0] + bounds[v][1]) / 2) for v in free])
    code.deviations(x0, s, alpha, reach)  # compile (or load numba's cache) once, outside the timings
    compiled = time.perf_counter() - started

    def evaluate(x):
        t0 = time.perf_counter()
        l1, l2 = code.deviations(np.asarray(x, dtype=float), s, alpha, reach)
        counter["n"] += 1
        counter["seconds"] += time.perf_counter() - t0
        return objective(l1, l2)

    constraints = {}
    for req in reqs:
        if req.key == "positive":
            constraints[req.name] = positive_constraint(code, pieces, margin)
        elif req.key == "fourier-nonnegative":
            constraints[req.name] = fourier_constraint(code, pieces, fam.support, req.dim, margin)
        elif req.key == "dispersion-stable":
            from kernelsym.design.stability import dispersion_constraint

            constraints[req.name] = dispersion_constraint(code, pieces, fam.support, req.alpha, margin)
    for s_fixed, expr in branch.fixed.items():
        if s_fixed in bounds and expr.free_symbols:
            lo, hi = bounds[s_fixed]
            constraints[f"bounds of {s_fixed}"] = bound_constraint(expr, free, lo, hi)
    lo = np.array([float(bounds[v][0]) for v in free])
    hi = np.array([float(bounds[v][1]) for v in free])
    return Problem(tuple(v.name for v in free), lo, hi, evaluate, constraints), code, integral, compiled


def _check_branch(branch: Branch, bounds: dict) -> str | None:
    """Why a branch is infeasible before any search (a fully fixed parameter outside its bounds), or None."""
    for s, expr in branch.fixed.items():
        if s in bounds and not expr.free_symbols:
            lo, hi = bounds[s]
            if not (bool(expr >= lo) and bool(expr <= hi)):
                return f"the equations fix {s} = {expr}, outside its bounds [{lo}, {hi}]"
    return None


def design(text: str, support, params, bounds: str | None = None, require=(), objective: str = "l1",
           name: str | None = None, step: float = 0.01) -> Design:
    """Design the best kernel of the family ``text`` (module docstring of :mod:`kernelsym.design`)."""
    from kernelsym.numeric.criteria import grid

    fam = family(text, support, params)
    box = parse_bounds(bounds, fam)
    reqs = parse_requirements(require)
    objective_name, objective_fn = parse_objective(objective)
    g = grid(step)
    groups = {r.name: equations(r, fam.pieces, fam.support) for r in reqs if r.kind == "equation"}
    branches = solve_equations(groups, fam.params, set(box))
    reasons = [_check_branch(b, box) for b in branches]
    usable = [b for b, why in zip(branches, reasons, strict=True) if why is None]
    if not usable:
        raise KernelError(f"infeasible constraints: {reasons[0]}")
    for b in usable:
        unbounded = [s.name for s in b.free if s not in box]
        if unbounded:
            fixed = ", ".join(s.name for s in b.fixed) or "none"
            raise KernelError(f"parameter(s) {', '.join(unbounded)} are not fixed by the equations (they fix: "
                              f"{fixed}): give --bounds {unbounded[0]}=LO:HI for the search")
    for b in usable:
        if b.free:
            from kernelsym.design.search import _scan_points

            lo = np.array([float(box[v][0]) for v in b.free])
            hi = np.array([float(box[v][1]) for v in b.free])
            points = _scan_points(lo, hi)[0]
        else:
            points = np.zeros((1, 0))
        _check_normalisation(_reduced(fam, b)[1], b.free, box, points)
    # the costly dispersion relation last: feasibility checks stop at the first constraint that fails
    inequalities = sorted((r for r in reqs if r.kind == "inequality"), key=lambda r: r.key == "dispersion-stable")
    best = None
    errors = []
    counter = {"n": 0, "seconds": 0.0}  # every objective evaluation of the run (all branches and floors)
    for b in usable:
        for margin in MARGINS[: 1 if not inequalities else len(MARGINS)]:
            try:
                problem, code, integral, compiled = _problem(fam, b, box, inequalities, objective_fn, g, margin,
                                                             counter)
                result = search(problem)
            except KernelError as exc:
                errors.append(str(exc))
                break
            cand = _Candidate(b, result, margin, code, problem, b.free, counter, compiled)
            done = finish(fam, reqs, box, objective_name, g, cand, len(branches), groups, name, objective_fn)
            if not inequalities or all(c["holds"] for c in done.checks) or margin == MARGINS[-1]:
                if best is None or done.objective < best.objective:
                    best = done
                break
    if best is None:
        raise KernelError(errors[0] if errors else "infeasible constraints")
    return best
