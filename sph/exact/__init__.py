"""Exact solutions (Toro's Riemann solver) and the error norms of a run against them."""
