"""The exact part of a design: the equation requirements solved with SymPy for the parameters they fix.

The equations (:func:`kernelsym.design.constraints.equations`) are polynomial in the parameters for
the usual families, and linear for families linear in their parameters. ``sympy.solve`` returns one
dict per solution branch, fixing some parameters as exact expressions of the others; the parameters
without bounds are offered to it first, so those with bounds stay free for the search when the
system leaves a choice. When there is no solution, the smallest set of requirements that cannot
hold together is named.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.parse.timelimit import OutOfTime, time_limit

__all__ = ["Branch", "solve_equations"]

SOLVE_SECONDS = 30.0


@dataclass(frozen=True)
class Branch:
    """One solution branch: ``fixed`` parameters as exact expressions of the ``free`` ones."""

    fixed: dict
    free: tuple[sp.Symbol, ...]
    fixed_by: dict


def _solve(eqs: list[sp.Expr], order: list[sp.Symbol]) -> list[dict]:
    eqs = [e for e in eqs if e != 0]
    if not eqs:
        return [{}]
    if any(not e.free_symbols for e in eqs):
        return []  # a non-zero constant must vanish
    try:
        with time_limit(SOLVE_SECONDS):
            found = sp.solve(eqs, order, dict=True)
    except OutOfTime:
        raise KernelError(f"the equations could not be solved exactly within {SOLVE_SECONDS:g} s: "
                          "use a family that is polynomial (ideally linear) in its parameters") from None
    except NotImplementedError:
        raise KernelError("SymPy cannot solve these equations exactly: use a family polynomial in its parameters") \
            from None
    return [s for s in found if all(v.is_real is not False for v in s.values())]


def _conflict(groups: dict, order: list[sp.Symbol]) -> str:
    """Name the smallest set of requirements whose equations have no common solution."""
    names = list(groups)
    for size in range(1, len(names) + 1):
        for subset in combinations(names, size):
            if not _solve([e for n in subset for _, e in groups[n]], order):
                if size == 1:
                    return f"{subset[0]} cannot hold for any value of the parameters"
                return f"{' and '.join(subset)} cannot hold together (no parameter values satisfy them all)"
    return "the equations have no real solution"


def _fixed_by(groups: dict, order: list[sp.Symbol], fixed: dict) -> dict:
    """For each fixed parameter, the smallest set of requirements that already fixes it (to the same value)."""
    names = list(groups)
    out = {}
    for size in range(1, len(names) + 1):
        for subset in combinations(names, size):
            partial = _solve([e for n in subset for _, e in groups[n]], order)
            if len(partial) != 1:
                continue
            for s, value in partial[0].items():
                if s in fixed and s not in out and not value.free_symbols & set(fixed) and \
                        sp.expand(value - fixed[s]) == 0:
                    out[s] = list(subset)
        if len(out) == len(fixed):
            break
    return {s: out.get(s, names) for s in fixed}


def solve_equations(groups: dict, params: tuple[sp.Symbol, ...], bounded: set) -> list[Branch]:
    """Solve the equations of every requirement (``groups``: name -> [(label, expr)]) exactly.

    Raises KernelError naming the requirements that cannot hold together.
    """
    order = [s for s in params if s not in bounded] + [s for s in params if s in bounded]
    solutions = _solve([e for eqs in groups.values() for _, e in eqs], order)
    if not solutions:
        raise KernelError(f"infeasible constraints: {_conflict(groups, order)}")
    branches = []
    for sol in solutions:
        fixed = {s: sp.simplify(v) if not v.is_polynomial() else sp.expand(v) for s, v in sol.items()}
        free = tuple(s for s in params if s not in fixed)
        branches.append(Branch(fixed, free, _fixed_by(groups, order, fixed)))
    return branches
