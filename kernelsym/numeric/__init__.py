"""The numeric layer: generated numba code for a kernel (codegen), lattice sums and the paper's criteria.

Everything here starts from :func:`kernelsym.numeric.codegen.numeric`; SymPy runs once per kernel, never in a loop.
"""
