"""One design run: family -> exact equations -> compiled family -> global search -> exact kernel, checked.

See :mod:`kernelsym.design` for the steps. :func:`design` is pure (it returns a :class:`Design`;
the CLI writes the kernel file and prints).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from kernelsym.design.constraints import equations, integral, parse_requirements
from kernelsym.design.degenerate import Degeneracy, classify
from kernelsym.design.family import Family, family
from kernelsym.design.inequalities import bound_constraint, fourier_constraint, positive_constraint
from kernelsym.design.result import Design, finish
from kernelsym.design.search import DEGENERATE, Problem, SearchResult, search
from kernelsym.design.solve import Branch, solve_equations
from kernelsym.errors import KernelError
from kernelsym.parse import parse_expression
from kernelsym.symbols import parameter, q

__all__ = ["Design", "lattice_design", "parse_bounds", "parse_objective"]

MARGINS = (0.0, 1e-10, 1e-8, 1e-6, 1e-4)  # floors tried on sampled inequalities until the exact check passes
DESIGN_SECONDS = 300.0
"""Wall-clock limit of a whole design run (exact equations, compile, search, exact checks): ``--time-limit``."""
MAX_SOURCE = 100_000
"""Characters of a family's generated code beyond which it is refused (numba would compile it for minutes)."""


class _Stage:
    """What the run is doing now (named when it runs out of time), said as a progress line after 2 s."""

    def __init__(self):
        self.now = "parsing the family and its constraints"

    @contextmanager
    def __call__(self, text: str):
        from kernelsym import progress

        previous, self.now = self.now, text
        with progress.waiting(f"design: {text}...", after=2.0):
            yield
        self.now = previous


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
    if len(free) == 1 and integral.is_polynomial(free[0]) and sp.degree(integral, free[0]) <= 12:
        (s,) = free
        lo, hi = bounds[s]
        roots = [r for r in sp.Poly(integral, s).real_roots() if bool(r >= lo) and bool(r <= hi)]
        if roots:
            raise KernelError(f"the normalisation integral {integral} vanishes at {s} = {roots[0]} inside the "
                              f"bounds [{lo}, {hi}]: narrow the bounds to exclude it")
        return
    f = sp.lambdify([free], integral, modules="math")
    values = np.array([float(f(x)) for x in points])  # points where the closed form is usable (Degeneracy)
    if values.size and np.any(np.sign(values) != np.sign(values[0])) or np.any(values == 0):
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
    """:func:`_reduce`, once per family and branch (the exact integral can take seconds)."""
    return _reduce(fam, tuple(branch.fixed.items()), branch.free)


@lru_cache(maxsize=16)
def _reduce(fam: Family, fixed: tuple, free: tuple):
    """The pieces with the fixed parameters substituted, and their exact normalisation integral (its real part
    when SymPy's closed form holds the imaginary unit: log(2 b - 1) + i pi for log(1 - 2 b), real parameters).

    A piece is expanded only where something was substituted: (1 + b q)**64 stays a power (expanded, its
    generated code is 280 kB that numba compiles for minutes, and its terms of 3^64 cancel)."""
    pieces = tuple(p.__class__(p.lo, p.hi, sp.expand(p.expr.subs(dict(fixed))) if fixed else p.expr)
                   for p in fam.pieces)
    total = _normalisation(pieces, free)
    if total.has(sp.I):
        total = sp.re(total)
    return pieces, total


def _compile(fam: Family, pieces, free, integral, x0, g, substituted: bool = False):
    """The family's generated code, compiled (or loaded from numba's cache) by one call at x0."""
    from kernelsym.numeric.familygen import numeric_family

    code = numeric_family(fam.text, [(p.lo, p.hi, p.expr) for p in pieces], free, fam.support, integral)
    if len(code.source) > MAX_SOURCE:
        how = ("the equations' solution is substituted and expanded: use a family whose pieces stay short so, or "
               "fewer equation constraints" if substituted else
               "write the family in a factored form (powers of sums, not their expansion)")
        raise KernelError(f"the family's generated code is {len(code.source)} characters (over {MAX_SOURCE}): numba "
                          f"would compile it for minutes; {how}")
    s, alpha = np.ascontiguousarray(g.s), np.ascontiguousarray(g.alpha)
    try:
        code.deviations(x0, s, alpha, float(fam.support) * alpha)
    except (ArithmeticError, ValueError):  # a degenerate midpoint: compiled all the same
        pass
    return code


def _guarded(g, size: int):
    """A constraint g(x) that is violated (-1 everywhere), never raising, where it cannot be evaluated."""
    def guarded(x):
        try:
            with np.errstate(all="ignore"):
                values = np.asarray(g(x), dtype=float)
        except (ArithmeticError, ValueError, TypeError):
            return np.full(size, -1.0)
        return np.where(np.isfinite(values), values, -1.0)

    return guarded


def _problem(fam: Family, branch: Branch, bounds: dict, reqs, objective, g, margin: float, counter: dict,
             stage: _Stage):
    """The compiled family of one branch and its search :class:`Problem` (degenerate values: objective inf)."""
    free = branch.free
    pieces, integral = _reduced(fam, branch)
    degeneracy = Degeneracy(pieces, free, integral)
    started = time.perf_counter()
    x0 = np.array([float((bounds[v][0] + bounds[v][1]) / 2) for v in free])
    with stage("compiling the family's code (numba; cached for the next run)"):
        code = _compile(fam, pieces, free, integral, x0, g, bool(branch.fixed))
    s, alpha = np.ascontiguousarray(g.s), np.ascontiguousarray(g.alpha)
    reach = float(fam.support) * alpha
    compiled = time.perf_counter() - started
    seen = counter.setdefault("degenerate", Counter())

    def evaluate(x):
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=float)
        counter["n"] += 1
        why = degeneracy.reason(x, code)
        value = math.inf
        if why is None:
            try:
                with np.errstate(all="ignore"):
                    l1, l2 = code.deviations(x, s, alpha, reach)
                    value = float(objective(l1, l2)) if math.isfinite(l1) and math.isfinite(l2) else math.nan
            except (ArithmeticError, ValueError, TypeError) as exc:
                why = classify(exc)
            if why is None and not math.isfinite(value):
                why, value = "not finite", math.inf
        if why is not None:
            seen[why] += 1
            value = math.inf
        counter["seconds"] += time.perf_counter() - t0
        return value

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
    constraints = {name: _guarded(c, c.size) for name, c in constraints.items()}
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


def _scan(box: dict, free) -> np.ndarray:
    """The search's scan points of the free parameters (one point, no coordinates, when none is free)."""
    if not free:
        return np.zeros((1, 0))
    from kernelsym.design.search import _scan_points

    lo = np.array([float(box[v][0]) for v in free])
    hi = np.array([float(box[v][1]) for v in free])
    return _scan_points(lo, hi)[0]


def _feasible_points(fam: Family, branch: Branch, box: dict) -> tuple[np.ndarray, Counter]:
    """The scan points where the branch's family is not degenerate (:mod:`kernelsym.design.degenerate`), and the
    count of the others by reason; checked before anything is compiled."""
    pieces, total = _reduced(fam, branch)
    degeneracy = Degeneracy(pieces, branch.free, total)
    points = _scan(box, branch.free)
    reasons = [degeneracy.reason(x) for x in points]
    return points[[why is None for why in reasons]], Counter(why for why in reasons if why)


def _no_kernel(branch: Branch, counts: Counter, total: int) -> str:
    """Why no value of a branch gives a kernel (every scan point degenerate)."""
    reasons = ", ".join(f"{why} at {n}" for why, n in counts.most_common())
    if not branch.free:
        return f"the constraints fix every parameter, and the kernel they give is degenerate ({reasons})"
    names = ", ".join(s.name for s in branch.free)
    return (f"no value of {names} in the bounds gives a kernel: of {total} scan points, {reasons}; move or narrow "
            "the bounds away from the poles and the values where the normalisation is not a finite, non-zero "
            "real number")


def lattice_design(text, support, params, bounds, require, objective, name, step, stage: _Stage) -> Design:
    """The design for an objective in l1 and l2 (the paper's lattice): :func:`kernelsym.design.design`'s steps."""
    from kernelsym.numeric.criteria import grid

    fam = family(text, support, params)
    box = parse_bounds(bounds, fam)
    reqs = parse_requirements(require)
    objective_name, objective_fn = parse_objective(objective)
    g = grid(step)
    with stage("solving the equation constraints exactly (SymPy)"):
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
    kept, refused = [], []
    with stage("checking where the family is degenerate and its normalisation"):
        for b in usable:
            points, counts = _feasible_points(fam, b, box)
            if not points.shape[0]:
                refused.append(_no_kernel(b, counts, sum(counts.values())))
                continue
            _check_normalisation(_reduced(fam, b)[1], b.free, box, points)
            kept.append(b)
    if not kept:
        raise KernelError(f"infeasible: {refused[0]}")
    # the costly dispersion relation last: feasibility checks stop at the first constraint that fails
    inequalities = sorted((r for r in reqs if r.kind == "inequality"), key=lambda r: r.key == "dispersion-stable")
    best = None
    errors = []
    counter = {"n": 0, "seconds": 0.0, "degenerate": Counter()}  # every objective evaluation of the run
    for b in kept:
        for margin in MARGINS[: 1 if not inequalities else len(MARGINS)]:
            try:
                problem, code, integral, compiled = _problem(fam, b, box, inequalities, objective_fn, g, margin,
                                                             counter, stage)
                floor = f" with a floor {margin:g} on the sampled inequalities" if margin else ""
                with stage(f"searching {', '.join(problem.names) or 'nothing'}{floor} (a scan of the bounds, "
                           "then SLSQP)"):
                    result = search(problem)
            except KernelError as exc:
                seen = ", ".join(f"{why} at {n}" for why, n in counter["degenerate"].most_common())
                errors.append(f"{exc} ({seen})" if str(exc) == DEGENERATE and seen else str(exc))
                break
            cand = _Candidate(b, result, margin, code, problem, b.free, counter, compiled)
            with stage("checking the designed kernel exactly"):
                done = finish(fam, reqs, box, objective_name, g, cand, len(branches), groups, name, objective_fn)
            if not inequalities or all(c["holds"] for c in done.checks) or margin == MARGINS[-1]:
                if best is None or done.objective < best.objective:
                    best = done
                break
    if best is None:
        raise KernelError(errors[0] if errors else "infeasible constraints")
    best.degenerate = dict(sorted(counter["degenerate"].items()))
    return best
