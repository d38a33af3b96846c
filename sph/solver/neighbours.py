"""O(N) neighbour search in 1D: particles kept sorted, neighbours found by a sweep.

For x sorted ascending, the neighbours j > i of particle i within the reach c h (c the
kernel's cut radius) are the contiguous range ``i < j < end[i]``; ``end`` is found by one
pointer that only moves forward, so the search costs O(N + pairs). Every unordered pair
(i, j) with r_ij < c h is then visited exactly once, from its left member.

Only the real particles move, so only the segment ``[lo, hi)`` is ever re-sorted; the fixed
ghosts stay at both ends of the arrays. Pairs of two ghosts are never needed.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def pair_ends(x, lo, hi, reach, end):
    """Fill ``end[i]`` (i < hi) with the first j > i such that x_j - x_i >= reach.

    Parameters
    ----------
    x : float64 array, sorted ascending
    lo, hi : int
        The real particles are ``[lo, hi)``; particles ``i >= hi`` (right ghosts) start no pair.
    reach : float
        The interaction radius c h.
    end : int64 array, len(x)
        Output; ``end[i] = i + 1`` for ``i >= hi``.

    Returns
    -------
    pairs : int
        The number of unordered pairs with at least one real member and r < reach.
    widest : int
        ``max(end[i] - i - 1)``, the longest neighbour range (sizes the thread halos).
    """
    n = x.size
    j = 0
    pairs = 0
    widest = 0
    for i in range(hi):
        if j <= i:
            j = i + 1
        while j < n and x[j] - x[i] < reach:
            j += 1
        end[i] = j
        widest = max(widest, j - i - 1)
        pairs += max(j - max(i + 1, lo), 0)  # pairs of two left ghosts are skipped
    for i in range(hi, n):
        end[i] = i + 1
    return pairs, widest


@njit(cache=True)
def is_sorted(x, lo, hi):
    """True when x[lo:hi] is ascending (ties allowed)."""
    for i in range(lo + 1, hi):
        if x[i] < x[i - 1]:
            return False
    return True


@njit(cache=True)
def fill_insertion_order(x, lo, hi, order):
    """``order[:hi - lo]`` = the stable permutation sorting x[lo:hi]: an insertion sort, O(N + inversions),
    cheap when nearly sorted; ``order`` (int64) is the caller's buffer, nothing is allocated."""
    for k in range(hi - lo):
        order[k] = k
    for k in range(1, hi - lo):
        key = order[k]
        value = x[lo + key]
        m = k - 1
        while m >= 0 and x[lo + order[m]] > value:
            order[m + 1] = order[m]
            m -= 1
        order[m + 1] = key


@njit(cache=True)
def insertion_order(x, lo, hi):
    """The stable permutation sorting x[lo:hi] (:func:`fill_insertion_order` into a new array)."""
    order = np.empty(hi - lo, dtype=np.int64)
    fill_insertion_order(x, lo, hi, order)
    return order


def sort_real(x, lo, hi, arrays) -> bool:
    """Sort the real segment ``[lo, hi)`` of ``x`` and of every array in ``arrays`` alike.

    Returns True when anything moved (rare: particles seldom overtake one another in 1D).
    """
    if is_sorted(x, lo, hi):
        return False
    order = insertion_order(x, lo, hi)
    for arr in (x, *arrays):
        arr[lo:hi] = arr[lo:hi][order]
    return True
