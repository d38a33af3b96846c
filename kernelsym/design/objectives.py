"""Objectives of ``kernelsym design``: the 1D lattice's l1 and l2, and simulation objectives found by name.

kernelsym runs no simulation and never imports sph (sph imports kernelsym). A simulation objective is a
plug-in: an object registered under its name as an entry point of the group :data:`GROUP`
(``[project.entry-points."kernelsym.objectives"]`` in a package's pyproject.toml; sph registers ``gresho`` and
``glass`` from :mod:`sph.studies.objectives`). It provides

* ``name``, ``dims`` (the dimensions it runs in), ``description``;
* ``settings(dim, neighbours, particles, t_end) -> dict``: the validated settings of a run (a KernelError
  with the reason for bad input), plain data;
* ``describe(settings) -> str``: one line for the result and the kernel file;
* ``executor(workers, scheduler)``: a context manager yielding ``run(tasks) -> [result, ...]`` (task order)
  that stays open over many batches (a process pool or a Dask client starts once), where a task is
  ``(name, what, x, seed, settings)``: ``what`` a :class:`kernelsym.kernel.Kernel`, a catalogue id, or a
  :class:`kernelsym.design.familykernel.FamilySpec` with ``x`` its parameter values (the family compiled once,
  :mod:`kernelsym.design.familykernel`), and a result a dict with ``value`` (a float, ``inf`` where the run
  failed or went unstable), ``status`` and ``seconds``.

The ``--objective`` expression may combine the names (``gresho + 10*l1``, ``Max(gresho/0.03, glass/0.004)``):
it is parsed by the whitelist parser (:func:`kernelsym.parse.parse_expression`), never ``eval``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from kernelsym.errors import KernelError

__all__ = ["GROUP", "LATTICE", "Objective", "available", "load", "parse"]

GROUP = "kernelsym.objectives"
LATTICE = ("l1", "l2")
DOCUMENTED = {"gresho": "sph", "glass": "sph"}  # named in the help even where the plug-in is not installed


def available() -> dict:
    """{name: entry point} of the installed simulation objectives."""
    from importlib.metadata import entry_points

    return {e.name: e for e in entry_points(group=GROUP) if e.name not in LATTICE}


def load(name: str):
    """The simulation objective ``name``; KernelError saying what to install when it is missing."""
    found = available()
    if name not in found:
        provider = DOCUMENTED.get(name)
        where = (f"the {provider} package provides it: it is not installed here (pip install -e . in the "
                 "kernelsym repository installs both)" if provider else "no installed package provides it")
        raise KernelError(f"--objective {name} needs the simulation objective '{name}' (entry point group "
                          f"{GROUP}); {where}")
    try:
        return found[name].load()
    except ImportError as exc:
        raise KernelError(f"--objective {name}: its plug-in {found[name].value} cannot be imported ({exc})") from None


@dataclass(frozen=True)
class Objective:
    """A parsed ``--objective``: its text, the lattice and simulation names it uses, and ``fn(**values)``."""

    text: str
    lattice: tuple[str, ...]
    simulations: tuple[str, ...]
    names: tuple[str, ...]
    fn: object

    def __call__(self, values: dict) -> float:
        return float(self.fn(*[values[n] for n in self.names]))


def parse(text: str | None) -> Objective:
    """``l1``, ``l2``, a simulation name or an expression in them."""
    from kernelsym.parse import parse_expression
    from kernelsym.symbols import parameter, q

    text = " ".join((text or "l1").split())
    names = tuple(dict.fromkeys([*LATTICE, *DOCUMENTED, *available()]))
    expr = parse_expression(text, names)
    used = tuple(n for n in names if parameter(n) in expr.free_symbols)
    if q in expr.free_symbols or not used:
        raise KernelError(f"--objective '{text}' must be an expression in {', '.join(names)} (e.g. l1, l1+l2, "
                          "gresho, gresho + 10*l1)")
    fn = sp.lambdify([parameter(n) for n in used], expr, modules="math")
    return Objective(text, tuple(n for n in used if n in LATTICE), tuple(n for n in used if n not in LATTICE),
                     used, fn)
