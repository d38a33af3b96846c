"""The kernel model: pieces, validation, user kernels from text and TOML files."""

import pickle

import pytest
import sympy as sp

from kernelsym import Kernel, KernelError, catalogue, q
from kernelsym.analysis.normalise import normalised
from kernelsym.kernelfile import loads

R = sp.Rational


def test_pieces_of_the_b_spline_cover_the_support_in_order():
    k = catalogue.get("b-spline")
    assert [(p.lo, p.hi) for p in k.pieces] == [(0, 1), (1, 2)]
    assert sp.expand(k.pieces[0].expr - (R(2, 3) - q**2 + q**3 / 2)) == 0
    assert sp.expand(k.pieces[1].expr - (2 - q) ** 3 / 6) == 0
    assert k.knots == (1,)


def test_infinite_support_gives_one_piece_to_infinity():
    k = catalogue.get("gaussian")
    assert not k.compact and k.support == sp.oo
    assert [(p.lo, p.hi) for p in k.pieces] == [(0, sp.oo)]


def test_max_and_abs_are_resolved_into_pieces():
    k = Kernel("tent", "tent", sp.Max(0, 1 - q) ** 2, 1)
    assert [(p.lo, p.hi) for p in k.pieces] == [(0, 1)]
    k2 = Kernel("kink", "kink", sp.Abs(q - 1) * sp.Max(0, 2 - q), 2)
    assert [(p.lo, p.hi) for p in k2.pieces] == [(0, 1), (1, 2)]


def test_adjacent_equal_branches_are_merged():
    w = sp.Piecewise((1 - q / 2, q < 1), (1 - q / 2, q < 2), (0, True))
    assert len(Kernel("lin", "lin", w, 2).pieces) == 1


@pytest.mark.parametrize("support", [0, -1, "0", "-2", "abc", None, sp.nan, "nan"])
def test_bad_support_is_a_kernel_error(support):
    with pytest.raises(KernelError):
        Kernel("x", "x", 1 - q / 2, support)


def test_other_symbols_and_undefined_at_zero_are_rejected():
    x = sp.Symbol("x")
    with pytest.raises(KernelError, match="symbols other than q"):
        Kernel("x", "x", x * q, 2)
    with pytest.raises(KernelError, match="not defined at q = 0"):
        Kernel("inv", "inv", 1 / q, 2)
    with pytest.raises(KernelError, match="not defined at q = 1/2"):
        Kernel("gap", "gap", sp.Piecewise((1, q > 1), (0, q > 3)), 4)


def test_from_expression_parses_safely_and_normalises():
    k = normalised(Kernel.from_expression("(1-q/2)**3*(3*q/2+1)", support=2, name="Wendland C2 1D"), 1)
    assert k.id == "wendland-c2-1d"
    assert sp.simplify(k.w - R(5, 8) * (1 - q / 2) ** 3 * (3 * q / 2 + 1)) == 0
    with pytest.raises(KernelError):
        Kernel.from_expression("__import__('os').system('true')", support=2)


def test_kernels_pickle_for_worker_processes():
    for k in catalogue.CATALOGUE:
        assert pickle.loads(pickle.dumps(k)) == k


def test_kernel_file_round_trip_and_errors():
    text = 'name = "My tent"\nsupport = 1\nw = "Max(0, 1 - q)**2"\nreferences = ["me"]\n'
    k = loads(text)
    assert sp.simplify(loads(text + "normalise = true\n").w - R(3, 2) * k.w) == 0
    assert (k.id, k.name, k.support, k.references) == ("my-tent", "My tent", 1, ("me",))
    k_inf = loads('name = "g"\nsupport = "inf"\nw = "exp(-q**2)"\n')
    assert k_inf.support == sp.oo
    for bad in ['name = "a"\nw = "q"\n', "not toml =", 'name="a"\nsupport=2\nw="q"\nextra=1\n',
                'name="a"\nsupport=true\nw="1-q/2"\n', 'name="a"\nsupport=2\nw="os.system(1)"\n']:
        with pytest.raises(KernelError):
            loads(bad)


def test_catalogue_unknown_id_suggests_close_ones():
    with pytest.raises(KernelError, match="did you mean b-spline"):
        catalogue.get("bspline")


def test_support_range_is_bounded():
    assert Kernel("x", "x", 1 - q / 1000, 1000).support == 1000
    assert Kernel("x", "x", 1 - 100 * q, "0.01").support == R(1, 100)
    for support in (1001, "1e300", 0.001, "1e-300"):
        with pytest.raises(KernelError, match="out of range"):
            Kernel("x", "x", 1 - q / 2, support)
