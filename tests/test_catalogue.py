"""The catalogue: Table 1 of the paper in order, the extra kernels, look-up by id."""

import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.errors import KernelError
from kernelsym.symbols import q

R = sp.Rational
TABLE1_IDS = ["gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice", "quartic",
              "cosine", "inverse-x-2"]
TABLE1_NAMES = ["Gaussian", "B-spline", "Double B-spline", "Q-spline", "Quadric 1", "Quadric 2", "Thrice", "Quartic",
                "Cosine", "1/X, 2"]


def test_table1_in_the_papers_order_numbered_1_to_10():
    assert [k.id for k in catalogue.TABLE1] == TABLE1_IDS
    assert [k.number for k in catalogue.TABLE1] == list(range(1, 11))
    assert [k.name for k in catalogue.TABLE1] == TABLE1_NAMES


def test_ids_are_unique_and_extras_unnumbered():
    ids = catalogue.ids()
    assert len(ids) == len(set(ids)) == len(catalogue.CATALOGUE)
    assert list(ids[:10]) == TABLE1_IDS
    assert all(k.number is None for k in catalogue.EXTRA)
    assert {"m5-quartic-spline", "super-gaussian", "wendland-c2-1d", "wendland-c6-3d"} <= set(ids)


def test_get_by_id_and_unknown_ids_name_close_ones():
    assert catalogue.get("q-spline").number == 4
    with pytest.raises(KernelError, match="b-spline"):
        catalogue.get("b-splin")
    with pytest.raises(KernelError, match="kernelsym list"):
        catalogue.get("nothing-like-it")


@pytest.mark.parametrize("kernel_id, support, knots", [
    ("gaussian", sp.oo, ()), ("b-spline", 2, (1,)), ("double-b-spline", 2, (1,)), ("q-spline", 3, (1, 2)),
    ("quadric-1", 2, ()), ("cosine", 2, ()), ("inverse-x-2", 2, ()), ("m5-quartic-spline", R(5, 2), (R(1, 2), R(3, 2))),
])
def test_supports_and_knots(kernel_id, support, knots):
    kernel = catalogue.get(kernel_id)
    assert kernel.support == support and kernel.knots == knots


def test_table1_expressions_as_printed():
    """Spot checks of Table 1: decimals entered as exact fractions (0.5 = 1/2, 1.25 = 5/4)."""
    spline = catalogue.get("b-spline").pieces[0].expr
    assert sp.expand(spline - (R(2, 3) - q**2 + R(1, 2) * q**3)) == 0
    inverse = catalogue.get("inverse-x-2").pieces[0].expr
    assert sp.simplify(inverse - (1 / (2 + q) + (q - 6) / 16) / (sp.log(4) - R(5, 4))) == 0
    assert not inverse.has(sp.Float)
    assert all(not k.w.has(sp.Float) for k in catalogue.CATALOGUE)


def test_the_papers_quartic_is_wendland_c2_after_normalisation():
    """5 (2 - q)^3 (3q + 2) / 128 = 5/8 (1 - q/2)^3 (3q/2 + 1): the only such pair in the catalogue."""
    from kernelsym.catalogue import identities, proportional, same_as

    assert identities() == (("quartic", "wendland-c2-1d", sp.Rational(5, 8)),)
    assert same_as("wendland-c2-1d") == ["quartic"] and same_as("b-spline") == []
    b = catalogue.get("b-spline")
    assert proportional(b.scaled(3), b) == 3 and proportional(b, catalogue.get("q-spline")) is None
    assert proportional(catalogue.get("quadric-1"), catalogue.get("quadric-2")) is None


def test_kernelsym_list_says_so(capsys):
    import json

    from kernelsym.cli import main

    assert main(["list"]) == 0
    assert "Quartic [quartic] is Wendland C2 (1D) [wendland-c2-1d] times 5/8" in capsys.readouterr().out
    assert main(["list", "--json", "-"]) == 0
    rows = {r["id"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["quartic"]["same_as"] == ["wendland-c2-1d"] and rows["gaussian"]["same_as"] == []
