"""Kernel design: the best kernel of a symbolic family under exact constraints (``kernelsym design``).

A family w(q; p) on [0, R) with declared parameters p (:mod:`kernelsym.design.family`) is
designed in four steps, one module each:

1. the equation requirements (criterion 2, Eq. 8; continuity at the knots and the support edge;
   moment2 = 0, Eq. 3) are solved exactly with SymPy (:mod:`kernelsym.design.solve`), fixing some
   parameters as exact values or expressions of the others;
2. the family with those substituted is compiled *once* with the remaining (free) parameters as
   arguments of its generated numba code (:mod:`kernelsym.numeric.familygen`);
3. the objective, a function of the paper's l1 and l2 (Eqs. 11-12) on the grid of ``kernelsym criteria``,
   is minimised over the free parameters within their bounds, globally (a scan, then SLSQP from the
   best separated points), under the inequality requirements (:mod:`kernelsym.design.search`,
   :mod:`kernelsym.design.inequalities`);
4. the optimum is written with exact values (the free ones as short decimals), normalised exactly,
   and checked: its ``kernelsym criteria`` gives the objective reported, and the exact analysis checks
   every requirement (:mod:`kernelsym.design.result`).
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.design.run import DESIGN_SECONDS, Design, _Stage, lattice_design
from kernelsym.errors import KernelError

__all__ = ["Design", "design"]


def design(text: str, support, params, bounds: str | None = None, require=(), objective: str = "l1",
           name: str | None = None, step: float = 0.01, seconds: float = DESIGN_SECONDS, dynamics=None) -> Design:
    """Design the best kernel of the family ``text`` (module docstring of :mod:`kernelsym.design`).

    The whole run (the exact equations, the compile, the search and the exact checks) has ``seconds`` of wall-clock
    time (:class:`kernelsym.parse.timelimit.time_limit`, the main thread only); beyond it a KernelError says
    what it was doing.
    """
    from kernelsym.parse.timelimit import OutOfTime, time_limit

    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise KernelError(f"the time limit must be a positive number of seconds, got {seconds!r}")
    from kernelsym.design.objectives import parse

    try:
        simulated = bool(parse(objective).simulations)  # names a simulation: kernelsym.design.simdesign
    except KernelError:
        simulated = False  # the lattice design's parser says what is wrong
    stage = _Stage()
    try:
        with time_limit(seconds), np.errstate(all="ignore"):  # degenerate values are found by their results
            if simulated:
                from kernelsym.design.dynamics import Settings
                from kernelsym.design.simdesign import design_dynamics

                return design_dynamics(text, support, params, bounds, require, objective, name, step,
                                       dynamics or Settings(), stage)
            return lattice_design(text, support, params, bounds, require, objective, name, step, stage)
    except OutOfTime:
        raise KernelError(f"the design did not finish within its time limit of {seconds:g} s (it was "
                          f"{stage.now}): give a coarser --step, narrower --bounds, fewer constraints or a simpler "
                          "family, or a longer --time-limit") from None
