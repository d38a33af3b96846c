"""``kernelsym design`` and its layers: the family's generated code against ``criteria``, the exact equations
against hand-solved ones, the three worked examples of docs/design.md, the kernel file it writes, bad input.

Tolerances: the family's generated code and the kernel's generated code print the same pieces differently,
so their l1, l2 agree to 1e-12 relative (both are sums of ~25 000 terms of size 1 in double precision);
the objective reported is computed by ``criteria`` on the written kernel itself, so it equals
``kernelsym criteria`` of the kernel file exactly.
"""

import json

import numpy as np
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import analyse, normalised
from kernelsym.analysis.fourier import fourier_sign
from kernelsym.cli import main
from kernelsym.design import design
from kernelsym.design.constraints import equations, parse_requirements
from kernelsym.design.family import family
from kernelsym.design.result import kernel_file, text
from kernelsym.design.solve import solve_equations
from kernelsym.errors import KernelError
from kernelsym.kernelfile import loads
from kernelsym.numeric.criteria import criteria, grid
from kernelsym.numeric.familygen import generate_family_source, numeric_family
from kernelsym.parse import parse_expression
from kernelsym.symbols import parameter, q

WENDLAND = "(1 - q/2)**3*(1 + 3*q/2 + b*q**2)"
POLY = "1 + a*q + b*q**2 + c*q**3 + d*q**4 + e*q**5 + f*q**6"
a, b, c, d, e, f = (parameter(n) for n in "abcdef")


def _code(text, params, values=None):
    fam = family(text, "2", params)
    pieces = [(p.lo, p.hi, p.expr) for p in fam.pieces]
    integral = 2 * sum(sp.integrate(p.expr, (q, p.lo, p.hi)) for p in fam.pieces)
    return fam, numeric_family("test-" + params, pieces, fam.params, fam.support, sp.expand(integral))


# --- the family's generated code ------------------------------------------------------------------

def test_family_code_at_b_0_is_the_quartic_of_criteria():
    _, code = _code(WENDLAND, "b")
    g = grid()
    l1, l2 = code.deviations(np.array([0.0]), g.s, g.alpha, 2.0 * g.alpha)
    ref = criteria(catalogue.get("quartic"), g)
    assert l1 == pytest.approx(ref.l1, rel=1e-12) and l2 == pytest.approx(ref.l2, rel=1e-12)
    M = np.empty((g.m, g.n))
    N = np.empty((g.m, g.n))
    code.sums(np.array([0.0]), g.s, g.alpha, 2.0 * g.alpha, M, N)
    assert np.max(np.abs(M - ref.M)) < 1e-14 and np.max(np.abs(N - ref.N)) < 1e-13


def test_family_source_is_deterministic_and_takes_the_parameters_as_arguments():
    fam = family(WENDLAND, "2", "b")
    pieces = [(p.lo, p.hi, p.expr) for p in fam.pieces]
    one = generate_family_source("w", pieces, fam.params, fam.support, 4 * b / 15 + sp.Rational(8, 5))
    two = generate_family_source("w", pieces, fam.params, fam.support, 4 * b / 15 + sp.Rational(8, 5))
    assert one == two
    assert "def wdw(q, p):" in one and "    p_0 = p[0]  # b" in one and "0.26666666666666666*p_0 + 1.6" in one


def test_parameter_names_cannot_clash_with_the_generated_code():
    fam, code = _code("(1 - q/2)**3*(1 + 3*q/2 + p*q**2 + math*q**3 + np*q)", "p,math,np")
    x = np.array([0.5, -0.1, 0.0])
    w, _ = code.wdw(1.0, x)
    assert w == pytest.approx(0.125 * (1 + 1.5 + 0.5 - 0.1), rel=1e-15)


def test_family_code_integral_and_values():
    _, code = _code(WENDLAND, "b")
    assert code.integral(np.array([3.0])) == pytest.approx(8 / 5 + 4 * 3 / 15, rel=1e-15)
    w, dw = code.wdw(1.0, np.array([2.0]))
    assert w == pytest.approx(0.125 * (1 + 1.5 + 2.0), rel=1e-15)
    assert dw == pytest.approx(0.125 * (1.5 + 4.0) - 1.5 * 0.25 * 4.5, rel=1e-15)
    assert code.wdw(2.0, np.array([2.0])) == (0.0, 0.0)


# --- the exact equations -----------------------------------------------------------------------------

def test_polynomial_family_c2_at_the_edge_and_criterion2_solved_exactly():
    fam = family(POLY, "2", "a,b,c,d,e,f")
    reqs = [r for r in parse_requirements(["criterion2", "continuity=C2"]) if r.kind == "equation"]
    groups = {r.name: equations(r, fam.pieces, fam.support) for r in reqs}
    (branch,) = solve_equations(groups, fam.params, {e, f})
    assert branch.free == (e, f)
    # by hand: w'(0) = a = 0; w(2) = w'(2) = w''(2) = 0 solved for b, c, d
    assert branch.fixed == {a: 0, b: -8 * e - 48 * f - sp.Rational(3, 2), c: 12 * e + 64 * f + 1,
                            d: -6 * e - 24 * f - sp.Rational(3, 16)}
    assert branch.fixed_by[a] == ["criterion2"] and branch.fixed_by[b] == ["criterion2", "continuity=C2"]
    w = fam.w.subs(branch.fixed)
    for n in range(3):
        assert sp.expand(sp.diff(w, q, n).subs(q, 2)) == 0


def test_moment2_equation_is_the_second_moment():
    fam = family("(1 - q/2)**3*(1 + 3*q/2 + b*q**2)", "2", "b")
    ((_, expr),) = equations(parse_requirements(["moment2=0"])[1], fam.pieces, fam.support)
    assert expr == sp.expand(sp.integrate(q**2 * fam.w, (q, 0, 2)))


def test_decimal_printing_reads_back_exactly():
    value = sp.Rational("0.806017510419")
    assert text(value) == "0.806017510419"
    assert parse_expression(text(value * q**2 + sp.Rational(3, 2) * q)) == value * q**2 + sp.Rational(3, 2) * q
    assert text(sp.Rational(-1, 3)) == "-1/3" and text(sp.Rational(3, 16)) == "3/16"


# --- worked example 1: the Wendland-type family by l1 --------------------------------------------------

@pytest.fixture(scope="module")
def wendland():
    return design(WENDLAND, "2", "b", bounds="b=-2:2", objective="l1", name="Wendland-type l1")


def test_example_1_wendland_type_family_beats_the_quartic(wendland):
    quartic = criteria(catalogue.get("quartic"))
    assert wendland.objective == wendland.l1
    assert wendland.l1 < quartic.l1 / 2.4  # 3.00e-3 against 7.54e-3
    b_opt = float(wendland.values[b])
    assert 0.7 < b_opt < 0.9
    assert wendland.search.agreed >= 4 and wendland.search.starts == 8
    assert wendland.objective_search == pytest.approx(wendland.objective, rel=1e-12)


def test_example_1_is_a_global_minimum_on_an_independent_scan(wendland):
    _, code = _code(WENDLAND, "b")
    g = grid()
    values = [code.deviations(np.array([x]), g.s, g.alpha, 2.0 * g.alpha)[0] for x in np.linspace(-2, 2, 401)]
    assert min(values) >= wendland.l1 * (1 - 1e-9)
    b_opt = float(wendland.values[b])
    for step in (-0.02, 0.02):  # neighbours through the ordinary kernel pipeline (codegen + criteria)
        other = family(WENDLAND, "2", "b").kernel({b: sp.Rational(str(b_opt + step))}, "neighbour")
        assert criteria(normalised(other, 1)).l1 > wendland.l1


def test_example_1_kernel_file_reproduces_the_objective(wendland, tmp_path, capsys):
    path = tmp_path / "w.toml"
    path.write_text(kernel_file(wendland))
    kernel = loads(path.read_text())
    assert kernel == wendland.kernel and dict(kernel.provenance)["method"] == "kernelsym design"
    assert main(["criteria", "--file", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kernels"][0]["l1"] == pytest.approx(wendland.objective, rel=1e-15)
    assert main(["analyse", "--file", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["moments"]["0"]["exact"] == "1"


# --- worked example 2: a polynomial, C2 at the edge, criterion 2, by l1 + l2; then a non-negative 3D FT ---------

@pytest.fixture(scope="module")
def polynomial():
    return design(POLY, "2", "a,b,c,d,e,f", bounds="e=-1:0,f=-0.1:0.1", require=["criterion2", "continuity=C2"],
                  objective="l1+l2", name="polynomial C2")


@pytest.fixture(scope="module")
def polynomial_ft3():
    return design(POLY, "2", "a,b,c,d,e,f", bounds="e=-1:0,f=-0.1:0.1",
                  require=["criterion2", "continuity=C2", "fourier-nonnegative=3"], objective="l1+l2",
                  name="polynomial C2 FT3")


def test_example_2_polynomial_c2_criterion2(polynomial):
    an = analyse(polynomial.kernel)
    assert an.criterion2 and an.dwdq_at_0 == 0
    edge = [k for k in an.knots if k.kind == "edge"][0]
    assert edge.jump_order >= 3  # w, w', w'' vanish at q = 2
    assert polynomial.values[a] == 0
    assert polynomial.objective == pytest.approx(polynomial.l1 + polynomial.l2, rel=1e-15)
    assert all(c["holds"] for c in polynomial.checks)
    assert polynomial.objective < 0.0125  # 1.244e-2; the B-spline (also C2) has l1 + l2 = 1.789e-2
    assert polynomial.search.agreed >= 4


def test_example_2_the_price_of_a_non_negative_3d_transform(polynomial, polynomial_ft3):
    assert fourier_sign(polynomial.kernel, 3)["nonnegative"] is False  # the constraint binds
    assert fourier_sign(polynomial_ft3.kernel, 3)["nonnegative"] is True
    assert [c["holds"] for c in polynomial_ft3.checks] == [True] * 4
    assert polynomial_ft3.objective > 3 * polynomial.objective  # 5.35e-2 against 1.24e-2


# --- worked example 3: a fourth-order kernel -------------------------------------------------------------

def test_example_3_fourth_order_kernel():
    res = design(POLY, "2", "a,b,c,d,e,f", bounds="f=-1:1", require=["criterion2", "continuity=C2", "moment2=0"],
                 objective="l1", name="fourth order")
    an = analyse(res.kernel)
    assert an.variance == 0 and an.error_order == 4
    assert set(res.branch.free) == {f}
    assert res.branch.fixed[e] == sp.Rational(1, 3) - sp.Rational(64, 9) * f
    assert an.positive.holds is False  # a fourth-order kernel has a negative lobe


# --- the command ---------------------------------------------------------------------------------------

def test_cli_json_pinned_keys_and_kernel_file(tmp_path, capsys):
    out = tmp_path / "k.toml"
    code = main(["design", "--family", WENDLAND, "--support", "2", "--params", "b", "--bounds", "b=-2:2",
                 "--out", str(out), "--json", "--name", "Wendland-type l1"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert {"params", "objective", "objective_name", "constraints", "evaluations", "kernel"} <= set(data)
    assert set(data["params"]) == {"b"} and {"exact", "value"} <= set(data["params"]["b"])
    assert data["params"]["b"]["exact"] is None and data["objective_name"] == "l1"
    assert data["kernel"]["kernel"] == "wendland-type-l1" and "fourier" in data["kernel"]
    assert data["evaluations"] > 1000 and data["evaluations_per_second"] > 0
    assert "method" in data["search"] and data["search"]["agreed"] <= data["search"]["starts"]
    assert out.read_text() == kernel_file(design(WENDLAND, "2", "b", bounds="b=-2:2", name="Wendland-type l1"))


def test_fixed_parameters_report_their_exact_values(capsys):
    code = main(["design", "--family", "(1 - q/2)**3*(1 + b*q + c*q**2)", "--support", "2", "--params", "b,c",
                 "--bounds", "c=-1:2", "--require", "criterion2", "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["params"]["b"] == {**data["params"]["b"], "exact": "3/2", "value": 1.5, "role": "fixed",
                                   "fixed_by": ["criterion2"]}


BAD = [
    (["--family", "q + b", "--support", "2", "--params", "b,c", "--bounds", "b=1:2"],
     "does not depend on the declared parameter(s) c"),
    (["--family", "q + c", "--support", "2", "--params", "b"], "unknown name 'c'"),
    (["--family", "1 - q/2 + b", "--support", "2", "--params", "b", "--bounds", "b=2:1"], "LO = 2 is not below HI = 1"),
    (["--family", "(1-q/2)**2*(1+b*q)", "--support", "2", "--params", "b", "--require", "criterion2,continuity=C2"],
     "criterion2 and continuity=C2 cannot hold together"),
    (["--family", "(1-q/2)**3*(1+b*q)", "--support", "2", "--params", "b", "--require", "criterion2",
      "--bounds", "b=0:1"], "fix b = 3/2, outside its bounds"),
    (["--family", "(1-q/2)**3*(1+b*q)", "--support", "2", "--params", "b", "--bounds", "b=-10:10"],
     "vanishes at b = -5/2 inside the bounds"),
    (["--family", "(1-q/2)**3*(1+b*q+c*q**2)", "--support", "2", "--params", "b,c", "--require", "criterion2"],
     "give --bounds c=LO:HI"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--require", "smooth"],
     "unknown requirement 'smooth'"),
    (["--family", "Piecewise((1-q+b, q<b), (0, True))", "--support", "2", "--params", "b"], "knots must be numbers"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "inf", "--params", "b"], "finite support"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "c=0:1"],
     "not a declared parameter"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "q"], "'q' is reserved"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "b=0:1",
      "--objective", "l3"], "unknown name 'l3'"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "b=0:1",
      "--out", "/nonexistent-dir/k.toml"], "does not exist"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "b=-1:1",
      "--require", "positive,moment2=0"], "fix b = -7/6, outside its bounds"),
    (["--family", POLY, "--support", "2", "--params", "a,b,c,d,e,f", "--bounds", "f=-1:1",
      "--require", "criterion2,continuity=C2,moment2=0,positive"], "positive cannot hold anywhere in the bounds"),
    (["--family", "__import__('os').system('echo hi') + b", "--support", "2", "--params", "b"],
     "attribute access '.system'"),
    (["--family", "b*q", "--support", "2", "--params", "os.system"], "'os.system' is not allowed"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "b=__import__('os'):1"],
     "unknown function '__import__'"),
    (["--family", "(1-q/2)**3*(1+b*q**2)", "--support", "2", "--params", "b", "--bounds", "b=0:1",
      "--objective", "l1.real"], "attribute access '.real'"),
]


@pytest.mark.parametrize(("argv", "message"), BAD)
def test_bad_input_is_one_error_line(argv, message, capsys):
    assert main(["design", *argv]) == 2
    out, err = capsys.readouterr()
    # an infeasibility found by the scan can come after a progress line ("design: searching ..."), which a
    # loaded machine prints once the wait passes its threshold; the error itself is still one line, the last
    lines = [line for line in err.splitlines() if not line.startswith("design: ")]
    assert out == "" and len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err
    assert err.endswith(lines[0] + "\n"), err


def test_library_raises_kernel_error_for_bad_input():
    with pytest.raises(KernelError, match="declare the family's parameters"):
        family("1 - q", "2", "")


# --- dispersion-stable (kernelsym.numeric.dispersion) -----------------------------------------------------

def test_dispersion_stable_moves_the_optimum_to_a_stable_kernel(wendland):
    from kernelsym.numeric.dispersion import dispersion

    assert not dispersion(wendland.kernel, 1.25).stable  # the l1 optimum pairs at alpha = 1.25
    res = design(WENDLAND, "2", "b", bounds="b=-1:1", require=["dispersion-stable=1.2:1.25"], name="stable")
    assert all(dispersion(res.kernel, a).stable for a in (1.2, 1.21, 1.22, 1.23, 1.24, 1.25))
    assert res.checks[-1]["holds"] and res.checks[-1]["check"].endswith("at 6 alphas")
    assert wendland.objective < res.objective < criteria(catalogue.get("quartic")).l1


# --- the report: a designed kernel beside the paper's, and how it was designed ------------------------------

def test_report_file_places_the_designed_kernel_and_says_how_it_was_designed(wendland, tmp_path, capsys):
    path = tmp_path / "designed.toml"
    path.write_text(kernel_file(wendland))
    out = tmp_path / "report"
    code = main(["report", "b-spline", "--file", str(path), "--shocktube", "none", "--no-pdf", "--no-figures",
                 "--quiet", "--out", str(out)])
    assert code == 0
    data = json.loads((out / "report.json").read_text())
    assert [d["id"] for d in data["designed"]] == ["wendland-type-l1"]
    assert dict(data["designed"][0]["design"])["parameters"].startswith("b = 0.806017")
    tex = (out / "report.tex").read_text()
    # like any user kernel: Table 1, sigma_d, moments, properties, criteria (and the tables added since)
    assert tex.count(r"Wendland-type l1 \textit{(user)}") >= 5
    table1 = tex[tex.index(r"\label{sec:table1}"):]
    assert r"Wendland-type l1 \textit{(user)}" in table1[:table1.index(r"\section", 10)]
    section = tex[tex.index(r"\section{Designed kernels}"):]
    assert r"\item[family]" in section and r"\item[search]" in section and "8 of 8 starts agreed" in section


def test_report_without_designed_kernels_has_no_designed_section():
    from kernelsym.report.designed import data as designed_data
    from kernelsym.report.designed import latex

    assert designed_data([catalogue.get("b-spline")]) == [] and latex({"designed": []}) == ""


def test_export_accepts_the_designed_kernel(wendland, tmp_path):
    path = tmp_path / "designed.toml"
    path.write_text(kernel_file(wendland))
    target = tmp_path / "designed.py"
    assert main(["export", "--file", str(path), "--format", "python", "--out", str(target), "--quiet"]) == 0
    assert "wendland-type-l1" in target.read_text()


# --- the sampled inequalities against the exact analysis -----------------------------------------------------

def test_sampled_positivity_and_fourier_sign_match_the_analysis():
    from kernelsym.design.inequalities import fourier_constraint, positive_constraint

    fam, code = _code(WENDLAND, "b")
    positive = positive_constraint(code, fam.pieces)
    assert positive(np.array([-2.0])).min() < 0  # 1 + 3q/2 - 2q^2 < 0 near q = 2
    assert positive(np.array([0.0])).min() >= 0
    quartic = catalogue.get("quartic")
    for dim in (1, 3):
        sampled = fourier_constraint(code, fam.pieces, fam.support, dim)(np.array([0.0])).min()
        exact = fourier_sign(quartic, dim)["min"]  # refined between grid points: at most the sampled value
        # the sampled grid (k step 0.05) misses the refined minimum by ~ W_hat'' dk^2 / 8: 2.5e-6 in 3D here
        assert exact <= sampled + 1e-12 and sampled == pytest.approx(exact, abs=1e-5)


def test_piecewise_cubic_with_c2_and_criterion2_is_the_b_spline_exactly():
    spline = "Piecewise((1 + a*q + b*q**2 + c*q**3, q < 1), (d*(2-q)**3, q < 2), (0, True))"
    res = design(spline, "2", "a,b,c,d", require=["criterion2", "continuity=C2"], name="cubic")
    assert res.values == {a: 0, b: sp.Rational(-3, 2), c: sp.Rational(3, 4), d: sp.Rational(1, 4)}
    assert res.kernel.pieces == normalised(catalogue.get("b-spline"), 1).pieces  # M4, exactly
    assert res.objective == criteria(catalogue.get("b-spline")).l1
    assert res.search.starts == 0 and res.search.method.startswith("none")


def test_fourier_nonnegative_1d_stops_at_the_analytic_limit_b_one_quarter():
    """At large k the 1D transform is 2 [w'''(0) - w'''(2) cos 2k] / k^4 + O(k^-6) (integration by parts; w, w',
    w'' vanish at q = 2 and w' at 0): w'''(0) = 6 - 9b and w'''(2-) = -3(1 + b), so W_hat >= 0 needs
    6 - 9b >= 3 + 3b, i.e. b <= 1/4."""
    res = design(WENDLAND, "2", "b", bounds="b=-2:2", require=["fourier-nonnegative=1"], name="ft1")
    assert 0.249 < float(res.values[b]) <= 0.25
    assert fourier_sign(res.kernel, 1)["nonnegative"] is True
    assert res.checks[-1]["holds"]


def test_sph_shocktube_accepts_the_designed_kernel(wendland, tmp_path, capsys):
    from sph.cli import main as sph_main

    path = tmp_path / "designed.toml"
    path.write_text(kernel_file(wendland))
    assert sph_main(["shocktube", "--file", str(path), "--steps", "5", "--quiet", "--json", "-"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["status"] == "ok" and run["steps"] == 5
    assert run["kernel"] == "wendland-type-l1"


# --- every command block of docs/design.md, as written ---------------------------------------------------------

def _doc_commands() -> list[list[str]]:
    """The commands of the ```sh blocks of docs/design.md (continuation lines joined), in order."""
    import re
    import shlex
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "design.md").read_text(encoding="utf-8")
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            if line.strip():
                commands.append(shlex.split(line))
    return commands


def test_docs_examples_run(tmp_path, monkeypatch, capsys):
    """Pasted as written (the Piecewise example failed that way with a TypeError), with a coarse --step 0.1."""
    commands = _doc_commands()
    assert len(commands) >= 8 and all(c[0] == "kernelsym" for c in commands)
    monkeypatch.chdir(tmp_path)
    for argv in commands:
        extra = ["--step", "0.1", "--quiet"] if argv[1] == "design" else []
        code = main([*argv[1:], *extra])
        captured = capsys.readouterr()
        assert code == 0, (argv, captured.err)
        assert "error" not in captured.err, captured.err
    m4 = loads((tmp_path / "m4.toml").read_text(), "m4.toml")
    assert normalised(m4, 1).pieces == normalised(catalogue.get("b-spline"), 1).pieces  # exactly M4
    assert {"wendland-l1.toml", "poly.toml", "fourth.toml", "m4.toml"} <= {p.name for p in tmp_path.iterdir()}


def test_fully_fixed_family_says_nothing_was_left_to_optimise(capsys):
    spline = "Piecewise((1 + a*q + b*q**2 + c*q**3, q < 1), (d*(2-q)**3, q < 2), (0, True))"
    argv = ["design", "--family", spline, "--support", "2", "--params", "a,b,c,d", "--require",
            "criterion2,continuity=C2", "--step", "0.1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "nothing was left to optimise: the constraints fix every parameter" in out
    assert main([*argv, "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["nothing_to_optimise"] is True and data["optimised"] == []
    assert {n: p["exact"] for n, p in data["params"].items()} == {"a": "0", "b": "-3/2", "c": "3/4", "d": "1/4"}
