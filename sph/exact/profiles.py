"""Profiles as data: the particles' x, rho, v, p, e and the exact Riemann solution at the same x and time.

:func:`profiles` gathers the arrays of one run (:class:`sph.run.ShockTubeResult`); :func:`to_csv`
and :func:`to_npz` give deterministic file contents (text with ``repr`` floats, an ``.npz`` zip with
fixed time stamps), written by the CLI (``sph shocktube --profiles FILE.csv|.npz``). The exact
solution is sampled with :func:`sph.exact.riemann.sample_profile` (Toro Sect. 4.5) at the time the
particles reached: ``t_end``, or the failure time of an unstable run.
"""

from __future__ import annotations

import io
import zipfile

import numpy as np

from sph.exact.riemann import sample_profile

COLUMNS = ("x", "rho", "v", "p", "e", "rho_exact", "v_exact", "p_exact", "e_exact")


def profiles(result) -> tuple[dict[str, np.ndarray], float]:
    """The columns of :data:`COLUMNS` (one row per real particle, in initial order) and their time."""
    s = result.summary
    t = s["t_end"] if s["failure"] is None else s["failure"]["time"]
    exact = sample_profile(result.solution, result.x, t) if t > 0 else \
        {k: np.full(result.x.shape, np.nan) for k in ("density", "velocity", "pressure", "energy")}
    table = {"x": result.x, "rho": result.rho, "v": result.v, "p": result.p, "e": result.e,
             "rho_exact": exact["density"], "v_exact": exact["velocity"], "p_exact": exact["pressure"],
             "e_exact": exact["energy"]}
    return {k: np.asarray(v, dtype=np.float64) for k, v in table.items()}, float(t)


def to_csv(table: dict[str, np.ndarray], t: float, kernel: str) -> str:
    """CSV text: a ``#`` comment line (kernel, time), the header, one row per particle (17 significant digits)."""
    lines = [f"# sph shocktube profiles: kernel {kernel}, t = {t!r}; *_exact = exact Riemann solution at x, t",
             ",".join(COLUMNS)]
    columns = [table[c] for c in COLUMNS]
    for row in zip(*columns, strict=True):
        lines.append(",".join(repr(float(v)) for v in row))
    return "\n".join(lines) + "\n"


def to_npz(table: dict[str, np.ndarray], t: float, kernel: str) -> bytes:
    """The bytes of an ``.npz`` (``numpy.load`` reads it): the columns, ``t`` and ``kernel``; byte-identical per input.

    Written by hand with :mod:`zipfile` because :func:`numpy.savez` stamps each member with the current time.
    """
    arrays = {**{c: table[c] for c in COLUMNS}, "t": np.array(t), "kernel": np.array(kernel)}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(array, order="C"), allow_pickle=False)
            zf.writestr(info, member.getvalue())
    return buf.getvalue()
