"""kernelsym.numeric.dispersion.zone: the most unstable modes over the whole first Brillouin zone.

The independent values of issue 19 are the acceptance tests; the search itself is tested against random
samples of the zone (nothing lower may exist) and against a twice finer scan (the refinement's answer must
not depend on the scan's resolution).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kernelsym import catalogue
from kernelsym.numeric import dispersion as D
from kernelsym.numeric.codegen import numeric
from kernelsym.numeric.dispersion import UndefinedRelation, dispersion, modes, zone
from kernelsym.numeric.lattices import LATTICES

M4 = catalogue.get("b-spline")


def test_m4_on_sc_pairs_from_1_07_along_the_body_diagonal():
    """The issue: M4 on sc pairs from alpha ~ 1.07 along (1,1,1) (not from 1.8, the axis' answer)."""
    assert not zone(M4, 1.05, 3).pairs
    z = zone(M4, 1.07, 3)
    assert z.pairs and not z.stable
    k = np.array(z.k_at_min_longitudinal)
    assert np.allclose(k, k[0], atol=1e-6) and k[0] > 0.99 * math.pi  # near R = pi (1,1,1)


def test_m4_on_sc_at_1_3_is_at_least_as_deep_as_the_issues_mode():
    z = zone(M4, 1.3, 3)
    issue = modes(M4, 1.3, LATTICES["sc"], [0.875 * math.pi * np.ones(3)]).longitudinal_ratio[0]
    assert abs(issue + 2.95e-4) < 0.005e-4
    assert z.pairs and z.min_longitudinal <= issue
    assert z.shear_unstable and z.min_ratio <= z.min_longitudinal


def test_wendland_c4_shears_at_long_waves_on_sc():
    """Wendland C4 (3D) at alpha = 1 on sc: transverse -0.113 at k -> 0 (brute force -0.111 at a box mode,
    tests/test_dispersion_lattices.py); its longitudinal branch is positive: a shear, not pairing."""
    z = zone(catalogue.get("wendland-c4-3d"), 1.0, 3)
    assert abs(z.min_transverse + 0.1129) < 5e-4 and z.branch_at_min == "transverse" and z.long_wave_at_min
    assert z.shear_unstable and not z.pairs and not z.stable and z.min_longitudinal > 0.05


def test_quadric_1_pairs_in_3d_although_its_transform_is_non_negative():
    """Along (1,1,0) the old axis-length line gave -0.0020 at |k| d = 0.824 pi; out to the zone boundary
    the longitudinal branch reaches -0.0048 near (pi, pi, 0)."""
    q1 = catalogue.get("quadric-1")
    assert abs(dispersion(q1, 1.8, 3, direction=[1, 1, 0]).min_ratio + 0.0020) < 0.5e-4
    z = zone(q1, 1.8, 3)
    assert z.pairs and z.min_longitudinal < -0.0047


def test_m4_on_the_square_lattice_pairs_from_1_25_toward_the_corner():
    assert not zone(M4, 1.24, 2).pairs
    z = zone(M4, 1.25, 2)
    assert z.pairs and np.allclose(z.k_at_min_longitudinal, math.pi, atol=0.01)


@pytest.mark.parametrize("kernel_id,alpha,name", [
    ("b-spline", 1.3, "sc"), ("b-spline", 1.6, "fcc"), ("quartic", 1.4, "bcc"), ("wendland-c2-3d", 1.5, "hex"),
    ("cosine", 1.3, "square"), ("thrice", 1.3, "line")])
def test_nothing_in_the_zone_is_lower(kernel_id, alpha, name):
    """2000 random wave vectors of the zone (and their ratio |k|^2): none below the search's minima."""
    lat = LATTICES[name]
    kernel = catalogue.get(kernel_id)
    z = zone(kernel, alpha, lat.dim, name)
    rng = np.random.default_rng(7)
    k = lat.zone_reduce(rng.uniform(-1, 1, (2000, lat.dim)) @ lat.reciprocal())
    r = modes(kernel, alpha, lat, k)
    assert r.ratio.min() >= z.min_ratio - 1e-12
    assert r.longitudinal_ratio.min() >= z.min_longitudinal - 1e-12
    sigma = np.sqrt(np.maximum(0.0, -r.ratio[:, 0] * np.sum(k**2, axis=1)))
    assert sigma.max() <= (z.fastest_growth["sigma"] if z.fastest_growth else 0.0) + 1e-12


@pytest.mark.parametrize("kernel_id,alpha,name", [("b-spline", 1.3, "sc"), ("quadric-1", 1.8, "fcc"),
                                                  ("b-spline", 1.3, "hex")])
def test_a_finer_scan_finds_the_same_minima(kernel_id, alpha, name, monkeypatch):
    """The scan's spacing rule (dk reach <= pi/4) is fine enough: with twice the DFT points per axis the
    refined minima agree, to 1e-10 for the lowest branch (continuous in k) and to 1e-6 for the labelled
    ones (the longitudinal minimum may sit where the label "most nearly along k" switches, a jump that the
    search resolves to its 1e-6 step)."""
    lat = LATTICES[name]
    kernel = numeric(catalogue.get(kernel_id), lat.dim)
    z = zone(kernel, alpha, lat.dim, name)
    size = D._dft_size
    monkeypatch.setattr(D, "_dft_size", lambda t, lattice: 2 * size(t, lattice))
    fine = zone(kernel, alpha, lat.dim, name)
    assert fine.scan["dft"] == 2 * z.scan["dft"]
    assert abs(fine.min_ratio - z.min_ratio) < 1e-10
    assert abs(fine.min_longitudinal - z.min_longitudinal) < 1e-6 and abs(fine.min_transverse - z.min_transverse) < 1e-6
    assert abs(fine.fastest_growth["sigma"] - z.fastest_growth["sigma"]) < 1e-8


def test_fastest_growth_maximises_sigma_not_minus_ratio():
    z = zone(M4, 1.3, 3)
    g = z.fastest_growth
    k = np.array(g["k"])
    assert abs(g["sigma"] - np.linalg.norm(k) * math.sqrt(-g["ratio"])) < 1e-9
    assert g["sigma"] >= np.linalg.norm(z.k_at_min) * math.sqrt(-z.min_ratio) - 1e-12
    assert g["branch"] in ("longitudinal", "transverse")


def test_1d_zone_is_the_line_relation_refined():
    for kernel_id in ("thrice", "cosine", "b-spline"):
        kernel = catalogue.get(kernel_id)
        old, z = dispersion(kernel, 1.3), zone(kernel, 1.3, 1)
        assert z.min_ratio <= old.min_ratio + 1e-15 and abs(z.min_ratio - old.min_ratio) < 1e-4
        assert z.stable == old.stable and z.pairs == (not old.stable) and not z.shear_unstable
        assert z.min_transverse is None and z.lattice == "line"


def test_undefined_relations_are_refused():
    with pytest.raises(UndefinedRelation, match="W' jumps") as info:
        zone(catalogue.get("quadric-2"), 1.0, 3)
    assert "q = 2" in info.value.reason
    with pytest.raises(UndefinedRelation, match="no neighbour") as info:
        zone(M4, 0.4, 3)
    assert "no neighbour" in info.value.reason
    with pytest.raises(UndefinedRelation, match="no neighbour"):
        zone(M4, 0.5, 2, "hex")  # R h = 1 d < the hexagonal nearest distance 1.0746 d
    assert zone(M4, 0.55, 2, "hex").stable  # 6 neighbours inside


def test_json_keys():
    data = zone(M4, 1.3, 3, "fcc").to_json()
    assert {"stable", "pairs", "shear_unstable", "min_ratio", "k_at_min", "branch_at_min", "fastest_growth",
            "lattice", "neighbours"} <= set(data)
    assert data["lattice"] == "fcc" and abs(data["neighbours"] - 4 * math.pi / 3 * 2.6**3) < 1e-9
    assert len(data["k_at_min"]) == 3 and data["branch_at_min"] in ("longitudinal", "transverse")
    assert zone(M4, 1.3, 3, "fcc").to_json() == data  # deterministic
    assert json.loads(json.dumps(data)) == data  # plain Python numbers: the standard library writes it


def _same(a, b) -> bool:
    """Two zone() outcomes identical: the JSON of a Zone bit for bit (floats compared exactly), or the same
    UndefinedRelation reason."""
    if isinstance(a, UndefinedRelation) or isinstance(b, UndefinedRelation):
        return isinstance(a, UndefinedRelation) and isinstance(b, UndefinedRelation) and a.reason == b.reason
    return json.dumps(a.to_json()) == json.dumps(b.to_json())


def _one_by_one(kernel, alphas, dim, lattice, decide=None):
    out = []
    for a in alphas:
        try:
            out.append(zone(kernel, a, dim, lattice, decide=decide))
        except UndefinedRelation as exc:
            out.append(exc)
    return out


@pytest.mark.parametrize("kernel_id, dim, lattice, alphas, decide", [
    ("b-spline", 1, "line", (0.4, 1.0, 1.3, 1.85, 2.45), None),   # 0.4: no neighbour inside the support
    ("quadric-2", 1, "line", (0.9, 1.0, 1.05), None),             # 1.0: W' jumps at a lattice point
    ("gaussian", 1, "line", (1.0, 2.0), None),                    # infinite support (the cut-off sum)
    ("thrice", 1, "line", (0.95, 1.1), "stable"),                 # the CLI's bisection questions
    ("b-spline", 2, "hex", (1.0, 1.3), None),
    ("b-spline", 2, "square", (1.2, 1.3), "pairs"),
    ("wendland-c4-3d", 3, "fcc", (1.0, 1.3), None),
])
def test_zones_are_zone_alpha_by_alpha_bit_for_bit(kernel_id, dim, lattice, alphas, decide):
    """zones() refines all alphas in lockstep with batched evaluations: each alpha's Zone must be exactly the
    one zone() gives alone (BLAS sums per zone, row by row work batched), and an undefined alpha its reason."""
    nk = numeric(catalogue.get(kernel_id), dim)
    together = D.zones(nk, list(alphas), dim, lattice, decide=decide)
    alone = _one_by_one(nk, alphas, dim, lattice, decide)
    assert all(_same(a, b) for a, b in zip(together, alone, strict=True))
    assert any(isinstance(z, D.Zone) for z in together)


def test_zones_raises_the_first_error_and_reports_progress():
    """A KernelError other than an undefined relation (here: the lattice sum reaches too far) is raised, as a
    loop of zone() calls would; progress lines name each alpha and the refinement."""
    lines = []
    D.zones(M4, [1.3, 1.4], 1, progress=lines.append)
    assert lines[:2] == ["alpha = 1.3 (1/2)", "alpha = 1.4 (2/2)"] and any("refining" in t for t in lines[2:])
    with pytest.raises(D.KernelError, match="too far"):
        D.zones(M4, [1.3, 50.0], 3)
    assert D.zones(M4, [0.3, 0.4], 1) and all(isinstance(z, UndefinedRelation) for z in D.zones(M4, [0.3, 0.4], 1))
