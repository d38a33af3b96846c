"""What every claim of :mod:`kernelsym.report.claims` shares: the verdicts, look-ups into the data, ranks.

A claim is a function of a :class:`Lookup` (the report's data dict with its paper kernels by id) that
returns ``(verdict, result, numbers, note)``; :func:`claim` and :func:`needs` attach what it states
and what it reads. The topic modules (:mod:`~kernelsym.report.claims_criteria`,
:mod:`~kernelsym.report.claims_shocktube`) define the claims, :func:`kernelsym.report.claims.evaluate`
runs them.
"""

from __future__ import annotations

import numpy as np

REPRODUCED, PARTLY, NOT, UNCHECKABLE = "reproduced", "partly", "not reproduced", "not checkable"
VERDICTS = (REPRODUCED, PARTLY, NOT, UNCHECKABLE)
PAPER = ("gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice", "quartic",
         "cosine", "inverse-x-2")


class Uncheckable(Exception):
    """Raised by a claim whose inputs exist but cannot decide it (the message says why)."""


class Lookup:
    """Look-ups into the data dict: paper kernels by id, their sections, the shock-tube runs."""

    def __init__(self, data: dict):
        self.data = data
        self.paper = {e["id"]: e for e in data["kernels"] if e["source"] == "paper"}
        runs = (data.get("shocktube") or {}).get("runs", [])
        self.runs = {r["kernel"]: r for r in runs if r["kernel"] in self.paper}

    def name(self, kid: str) -> str:
        e = self.paper.get(kid) or next((e for e in self.data["kernels"] if e["id"] == kid), None)
        return e["name"] if e else kid

    def names(self, ids) -> str:
        """The kernels' names, comma-separated (``none`` for no kernel)."""
        return ", ".join(self.name(k) for k in ids) or "none"

    def section(self, kid: str, key: str):
        e = self.paper.get(kid)
        return None if e is None else e.get(key)

    def missing(self, ids, key: str) -> list[str]:
        return [k for k in ids if self.section(k, key) is None]

    def values(self, key: str, ids=PAPER) -> dict:
        return {k: self.paper[k]["criteria"][key] for k in ids}

    def ranks(self, key: str) -> dict:
        """Rank 1 = smallest among the paper's ten (ties: order of Table 1)."""
        v = self.values(key)
        order = sorted(PAPER, key=lambda k: (v[k], PAPER.index(k)))
        return {k: order.index(k) + 1 for k in PAPER}


def rankdata(values) -> np.ndarray:
    """Ranks 1..n of ``values``, ties given the average of their ranks."""
    a = np.asarray(values, dtype=float)
    order = np.argsort(a, kind="stable")
    ranks = np.empty(a.size)
    ranks[order] = np.arange(1, a.size + 1)
    for v in np.unique(a):
        ranks[a == v] = ranks[a == v].mean()
    return ranks


def spearman(x, y) -> float | None:
    """Spearman's rank correlation (Pearson's of the average ranks); None when a side is constant."""
    rx, ry = rankdata(x), rankdata(y)
    if len(rx) < 2 or np.all(rx == rx[0]) or np.all(ry == ry[0]):
        return None
    rx, ry = rx - rx.mean(), ry - ry.mean()
    return float(np.dot(rx, ry) / np.sqrt(np.dot(rx, rx) * np.dot(ry, ry)))


def claim(cid: str, where: str, text: str, test: str):
    """Mark a claim: the decorated function returns (verdict, result, numbers, note) from a :class:`Lookup`.

    A claim that needs a section (``"criteria"``, ``"analysis"``) of some kernels, or shock-tube runs, names
    them through ``needs``/``runs`` attributes set by :func:`needs`; missing ones make it ``not checkable``.
    """

    def mark(fn):
        fn.meta = (cid, where, text, test)
        return fn

    return mark


def needs(key: str | None, ids=PAPER, runs=()):
    """Declare the kernels (and shock-tube runs) a claim reads."""

    def mark(fn):
        fn.needs = (key, tuple(ids), tuple(runs))
        return fn

    return mark


def g3(x) -> str:
    """``x`` to three significant digits, ``none`` for None."""
    return "none" if x is None else f"{x:.3g}"


def ordinal(n: int) -> str:
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(n, f"{n}th")
