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

from kernelsym.design.run import Design, design

__all__ = ["Design", "design"]
