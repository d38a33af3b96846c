"""``kernelsym report``: golden .tex, determinism, claims from data, user kernels, failures, PDF, helpers."""

import copy
import json
import os
import re
from pathlib import Path

import pytest

from kernelsym import catalogue
from kernelsym.cli import main
from kernelsym.report import claims, make_report, pdf, render
from kernelsym.report import data as D

GOLDEN = Path(__file__).parent / "golden" / "report_small.tex"
SMALL = ["report", "b-spline", "quadric-1", "--shocktube", "b-spline", "--particles", "400", "--no-pdf",
         "--no-figures", "--quiet"]
FIXED_VERSIONS = {"python": "3.x", "kernelsym": "0.1.0", "sympy": "x", "numpy": "x", "numba": "x", "mpmath": "x",
                  "matplotlib": "x"}
FIXED_PROVENANCE = {"version": "0.1.0", "command": "kernelsym report b-spline quadric-1 (test)", "commit": None}
WENDLAND = "Piecewise(((1-q/2)**3*(3*q/2+1), q < 2), (0, True))"


def verdicts(items) -> dict:
    return {c["id"]: c["verdict"] for c in items}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small report twice (b-spline + quadric-1, shock tube for b-spline at N = 400), versions pinned."""
    mp = pytest.MonkeyPatch()
    mp.setattr(D, "versions", lambda: dict(FIXED_VERSIONS))
    mp.setattr(D, "provenance", lambda command=None: dict(FIXED_PROVENANCE))
    outs = []
    try:
        for i in range(2):
            out = tmp_path_factory.mktemp(f"small{i}")
            assert main([*SMALL, "--out", str(out)]) == 0
            outs.append(out)
    finally:
        mp.undo()
    return outs


@pytest.fixture(scope="module")
def ten(tmp_path_factory):
    """The ten Table 1 kernels: analysis and criteria (no shock tube, figures or PDF)."""
    out = tmp_path_factory.mktemp("ten")
    return make_report(catalogue.TABLE1, [], out, pdf=False, figures=False, warn=lambda line: None).data


def test_golden_tex(small, request):
    text = (small[0] / "report.tex").read_text(encoding="utf-8")
    if request.config.getoption("--update-golden") or os.environ.get("KERNELSYM_UPDATE_GOLDEN") == "1":
        GOLDEN.write_text(text, encoding="utf-8")
    assert text == GOLDEN.read_text(encoding="utf-8"), "run 'pytest --update-golden' after a deliberate change"


def test_two_runs_give_the_same_bytes(small):
    assert (small[0] / "report.tex").read_bytes() == (small[1] / "report.tex").read_bytes()
    first, second = (json.loads((d / "report.json").read_text()) for d in small)
    first.pop("timing"), second.pop("timing")
    assert first == second


def test_small_report_content(small):
    data = json.loads((small[0] / "report.json").read_text())
    tex = (small[0] / "report.tex").read_text()
    assert [k["id"] for k in data["kernels"]] == ["b-spline", "quadric-1"]
    assert [r["kernel"] for r in data["shocktube"]["runs"]] == ["b-spline"]
    run = data["shocktube"]["runs"][0]
    assert run["status"] == "ok" and 0.2 < run["shock_position"] < 0.25
    assert set(run["errors"]) == {"density", "pressure", "velocity", "energy"}
    assert set(data["timing"]) >= {"analysis", "criteria", "shocktube", "render", "total"}
    assert "timing" not in tex and "compile_s" not in tex
    quadric = data["kernels"][1]["analysis"]
    assert quadric["dwdq_at_0"]["exact"] == "-3/4" and quadric["criterion2"] is False
    assert r"$- \frac{3}{4}$" in tex  # exact dW/dq(0) of Quadric 1, typeset by SymPy
    assert r"\begin{cases}" in tex and r"\frac{\left(2 - q\right)^{3}}{6}" in tex
    # with only two paper kernels most claims cannot be decided, and say so
    v = verdicts(data["claims"])
    assert v["criterion2"] == claims.UNCHECKABLE and v["shock-position"] == claims.REPRODUCED


def test_claims_on_the_ten_kernels(ten):
    v = verdicts(ten["claims"])
    assert set(v.values()) <= set(claims.VERDICTS)
    assert v["table1-dwdq"] == v["criterion2"] == claims.REPRODUCED
    assert v["best-kernels"] == claims.REPRODUCED  # Q-spline and Gaussian lead both rankings
    assert v["N-half"] == claims.REPRODUCED
    assert v["quadric2-shock"] == claims.UNCHECKABLE  # no shock tube in this report
    assert claims.evaluate(ten) == ten["claims"]  # a pure function of the data


def test_claim_verdicts_follow_the_data(ten):
    changed = copy.deepcopy(ten)
    entry = next(e for e in changed["kernels"] if e["id"] == "quadric-2")
    entry["criteria"]["l1"] = 1e-9  # Quadric 2 now the best by l1
    v = verdicts(claims.evaluate(changed))
    assert v["best-kernels"] != claims.REPRODUCED
    assert v["quadric2-l1"] == claims.NOT
    entry["criteria"]["l1"] = 10.0  # and now the worst
    assert verdicts(claims.evaluate(changed))["quadric2-l1"] == claims.REPRODUCED
    for e in changed["kernels"]:
        if e["id"] == "quadric-1":
            e["analysis"]["criterion2"] = True
    result = next(c for c in claims.evaluate(changed) if c["id"] == "criterion2")
    assert result["verdict"] == claims.PARTLY and "1/X, 2" in result["result"]


def _run(kid, status="ok", density=0.01, shock=0.222):
    errors = {f: {"L1": density, "L2": density, "Linf": density} for f in ("density", "pressure", "velocity",
                                                                           "energy")}
    near = {"ahead": {"count": 5, "density": 0.04, "pressure": 0.04},
            "plateau": {"count": 5, "density": -0.01, "pressure": -0.01}}
    failure = None if status == "ok" else {"step": 12, "time": 0.036, "particle": 3, "reason": "density <= 0"}
    return {"kernel": kid, "name": kid, "status": status, "failure": failure, "errors": errors,
            "shock_position": shock if status == "ok" else None, "relative_L1": {"density": 0.02, "pressure": 0.02},
            "near_shock": near, "summary": {"window": [-0.4, 0.4]}}


def _with_runs(ten, runs):
    data = copy.deepcopy(ten)
    data["shocktube"] = {"params": {}, "exact": {"t_end": 0.15, "shock": 0.2227, "rarefaction_head": -0.1775,
                                                 "rarefaction_tail": -0.0563}, "runs": runs}
    return verdicts(claims.evaluate(data))


def test_shock_tube_claims_from_data(ten):
    runs = [_run("q-spline"), _run("quadric-1"), _run("quadric-2", "unstable"), _run("quartic")]
    v = _with_runs(ten, runs)
    assert v["quadric2-shock"] == claims.REPRODUCED and v["agree-well"] == claims.REPRODUCED
    assert v["shock-position"] == v["rarefaction"] == claims.REPRODUCED
    runs[2] = _run("quadric-2", density=0.011)  # stable and close to exact: the paper's claim fails
    runs[1] = _run("quadric-1", shock=0.30)
    v = _with_runs(ten, runs)
    assert v["quadric2-shock"] == claims.NOT and v["shock-position"] == claims.PARTLY
    # no run reached the end: only the exact shock is in range, which is not the paper's observation
    v = _with_runs(ten, [_run(k, "unstable") for k in ("q-spline", "quadric-1", "quadric-2", "quartic")])
    assert v["shock-position"] == claims.PARTLY


def test_quadric2_far_but_stable_depends_on_the_other_time_steps(ten):
    runs = [_run("q-spline"), _run("quadric-1"), _run("quadric-2", density=0.1), _run("quartic")]
    stable = [{"dt_factor": f, "dt": 0.003 * f, "courant": 0.237 * f, "steps": round(50 / f), "status": "ok",
               "failure": None} for f in (0.5, 2.0)]
    runs[2]["probes"] = stable
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.PARTLY  # far, stable at every time step
    runs[2]["probes"] = [stable[0], {**stable[1], "status": "unstable",
                                     "failure": {"step": 15, "time": 0.09, "particle": 0, "reason": "x"}}]
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.REPRODUCED  # far, and unstable at 2 dt
    # ... unless the others go unstable at 2 dt too: then it is that time step's limit, not Quadric 2's
    for k in (0, 1, 3):
        runs[k]["probes"] = [stable[0], {**stable[1], "status": "unstable", "failure": {"step": 20, "time": 0.12,
                                                                                         "particle": 1, "reason": "x"}}]
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.PARTLY
    runs[1]["probes"], runs[3]["probes"] = [stable[0], stable[1]], [stable[0], stable[1]]  # 2 of 3 others stable
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.REPRODUCED


def _critical(data, runs) -> dict:
    data = copy.deepcopy(data)
    data["shocktube"] = {"params": {}, "exact": {}, "runs": runs}
    return next(c for c in claims.evaluate(data) if c["id"] == "criterion1-critical")


def test_criterion1_critical_compares_spearman_correlations(ten):
    changed = copy.deepcopy(ten)
    crit = {e["id"]: e["criteria"] for e in changed["kernels"]}
    # l1 ranks q-spline, b-spline, cosine, quartic, quadric-2, quadric-1; swap two disjoint pairs by l2 (b-spline /
    # cosine and quadric-2 / quadric-1), so that leaving out any one kernel still leaves the two orders different
    crit["b-spline"]["l2"], crit["cosine"]["l2"] = 0.02, 0.01
    crit["quadric-2"]["l2"], crit["quadric-1"]["l2"] = 0.5, 0.3
    ids = ("q-spline", "b-spline", "cosine", "quartic", "quadric-2", "quadric-1")
    by_l1, by_l2 = (sorted(ids, key=lambda k, key_=key: crit[k][key_]) for key in ("l1", "l2"))
    assert by_l1 == list(ids) and by_l2 == ["q-spline", "cosine", "b-spline", "quartic", "quadric-1", "quadric-2"]
    c = _critical(changed, [_run(k, density=0.01 * (1 + by_l1.index(k))) for k in ids])
    assert c["verdict"] == claims.REPRODUCED and c["numbers"]["rho"]["l1"] == pytest.approx(1.0)
    assert c["numbers"]["jackknife_ties"] == c["numbers"]["jackknife_reversals"] == []
    assert _critical(changed, [_run(k, density=0.01 * (1 + by_l2.index(k))) for k in ids])["verdict"] == claims.NOT


def test_criterion1_critical_is_not_decided_by_one_kernel(ten):
    crit = {e["id"]: e["criteria"] for e in ten["kernels"]}
    ids = ("q-spline", "b-spline", "cosine", "quartic", "quadric-1")  # only B-spline and Cosine swap places by l2
    by_l1 = sorted(ids, key=lambda k: crit[k]["l1"])
    c = _critical(ten, [_run(k, density=0.01 * (1 + by_l1.index(k))) for k in ids])
    # rho(l1) = 1 > rho(l2), but leaving out B-spline or Cosine makes the two orders the same: no verdict
    assert c["numbers"]["rho"]["l1"] > c["numbers"]["rho"]["l2"]
    assert c["verdict"] == claims.UNCHECKABLE and set(c["numbers"]["jackknife_ties"]) == {"b-spline", "cosine"}
    assert "B-spline or Cosine" in c["note"] and "rests on a single kernel" in c["note"]
    # on the real criteria of the ten, l1 and l2 differ only for B-spline and Cosine: the note says so
    assert "but for B-spline, Cosine" in c["note"] and "no set of runs of the paper's kernels" in c["note"]


def test_criterion1_critical_checks_the_papers_argument(ten):
    runs = [_run("q-spline"), _run("quadric-1", density=0.0115), _run("quadric-2", density=0.135), _run("quartic")]
    c = _critical(ten, runs)
    assert c["verdict"] == claims.UNCHECKABLE  # the four rank the same by l1 and by l2
    # the paper: Quadric 2 has the largest l1 and the worst run; here Quadric 1's l1 is the larger
    assert "the worst run is Quadric 2's and the largest l1 Quadric 1's" in c["note"]
    assert "l1 alone does not explain the worst run" in c["note"]
    assert "Pearson of the logarithms over the 4 stable runs" in c["result"]


def test_rank_correlation():
    assert claims.rankdata([3.0, 1.0, 1.0, 7.0]).tolist() == [3.0, 1.5, 1.5, 4.0]
    assert claims.spearman([1, 2, 3, 4], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert claims.spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    # ranks (1, 2, 3, 4) against (2.5, 1, 2.5, 4); centred: (-1.5, -0.5, 0.5, 1.5), (0, -1.5, 0, 1.5)
    assert claims.spearman([1, 2, 3, 4], [5, 1, 5, 9]) == pytest.approx(3.0 / (5 * 4.5) ** 0.5)
    assert claims.spearman([1, 1, 1], [1, 2, 3]) is None


def test_user_kernel_joins_every_table(tmp_path, capsys):
    code = main(["report", "b-spline", "--expr", WENDLAND, "--support", "2", "--name", "Wendland test",
                 "--normalise", "--shocktube", "none", "--no-pdf", "--no-figures", "--quiet", "--out", str(tmp_path),
                 "--json", str(tmp_path / "out.json")])
    assert code == 0
    assert capsys.readouterr() == ("", "")  # --quiet: no progress, no summary line; the JSON went to its file
    data = json.loads((tmp_path / "out.json").read_text())
    user = data["kernels"][-1]
    assert user["source"] == "user" and user["status"] == "ok"
    assert user["analysis"]["sigma"]["1"]["exact"] == "1"  # normalised by its exact sigma_1 = 5/8
    assert [r["kernel"] for r in data["rankings"]["l1"]].count("wendland-test") == 1
    tex = (tmp_path / "report.tex").read_text()
    assert tex.count(r"Wendland test \textit{(user)}") == 6  # Table 1, sigma_d, moments, properties, companions, criteria


def test_default_selection_and_shock_tube_set():
    from kernelsym.cli.common import Parser
    from kernelsym.cli.report import add_arguments, report_kernels, shock_kernels

    parser = Parser()
    add_arguments(parser)
    args = parser.parse_args(["--expr", WENDLAND, "--support", "2", "--name", "Mine"])
    kernels = report_kernels(args)
    assert [k.id for k in kernels] == [k.id for k in catalogue.TABLE1] + ["mine"]
    assert [k.id for k in shock_kernels(None, kernels)] == ["q-spline", "quadric-1", "quadric-2", "quartic", "mine"]
    assert [k.id for k in shock_kernels("quartic, b-spline", kernels)] == ["quartic", "b-spline"]
    assert shock_kernels("none", kernels) == []
    assert [k.id for k in shock_kernels("table1,mine", kernels)] == [k.id for k in catalogue.TABLE1] + ["mine"]
    args = parser.parse_args(["b-spline", "quadric-1"])
    assert [k.id for k in shock_kernels(None, report_kernels(args))] == ["quadric-1"]


def test_failing_sections_do_not_stop_the_report(tmp_path, monkeypatch):
    bad = catalogue.get("thrice").scaled(1, id="broken", name="Broken")
    real = D.analysis_section

    def analysis(kernel):
        if kernel.id == "broken":
            raise RuntimeError("boom in analysis")
        return real(kernel)

    monkeypatch.setattr(D, "analysis_section", analysis)
    monkeypatch.setattr(D, "shock_task", lambda task: ValueError("no run today"))
    warnings = []
    files = make_report([catalogue.get("b-spline"), bad], [bad], tmp_path, pdf=False, figures=False,
                        warn=warnings.append)
    entry = files.data["kernels"][1]
    assert entry["status"] == "failed" and entry["failures"][0] == {"stage": "analysis",
                                                                     "message": "RuntimeError: boom in analysis"}
    assert entry["criteria"] is not None  # the next stage still ran for it
    assert files.data["shocktube"]["runs"][0]["status"] == "failed"
    assert any("analysis of broken failed" in w for w in warnings)
    assert any("shocktube of broken failed" in w for w in warnings)
    tex = files.tex.read_text()
    assert "boom in analysis" in tex and "no run today" in tex and r"\section{Failures}" in tex


def test_unnormalisable_user_kernel_is_a_failed_entry(tmp_path, capsys):
    code = main(["report", "b-spline", "--expr", "1/(1+q)", "--support", "inf", "--name", "Slow", "--no-pdf",
                 "--no-figures", "--shocktube", "none", "--out", str(tmp_path)])
    assert code == 0
    err = capsys.readouterr().err
    assert "warning: analysis of slow failed" in err and "report: analysis 2/2: slow" in err
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["kernels"][1]["status"] == "failed" and data["kernels"][0]["status"] == "ok"


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["report", "--particles", "7", "--out", str(tmp_path)]) == 2
    assert main(["report", "b-spline", "--shocktube", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("error: ") for line in err)
    assert not (tmp_path / "report.tex").exists()


def test_pdf_compiles_with_figures_and_counts_pages(tmp_path, monkeypatch):
    files = make_report([catalogue.get("b-spline")], [catalogue.get("b-spline")], tmp_path, warn=lambda x: None)
    assert files.pdf == tmp_path / "report.pdf" and files.data["output"]["errors"] == []
    names = set(files.data["figures"]["files"])
    assert {"fig2", "fig3", "fig4", "fig5", "fig6", "fig7"} <= names
    assert all((tmp_path / p).exists() for p in files.data["figures"]["files"].values())
    assert r"\includegraphics" in files.tex.read_text()
    pages = files.data["output"]["pages"]
    assert 7 <= pages <= 12
    log = (tmp_path / "report.log").read_text(encoding="utf-8", errors="replace")
    assert "undefined" not in log.lower()  # no '??' reference, no undefined control sequence
    overfull = [float(x) for x in re.findall(r"Overfull \\hbox \(([\d.]+)pt too wide\)", log)]
    assert max(overfull, default=0.0) < 1.0, "a table or line runs into the margin"
    monkeypatch.setattr(pdf.shutil, "which", lambda name: None)  # the fallback: /Type /Pages /Count
    assert pdf.page_count(files.pdf) == pages
    assert not list(tmp_path.glob(".latex-*")) and not list(tmp_path.glob(".figures-*"))


def test_fig7_leaves_out_unstable_runs_and_says_so(ten):
    data = copy.deepcopy(ten)
    data["shocktube"] = {"params": {}, "exact": {}, "runs": [_run("q-spline"), _run("double-b-spline", "unstable")]}
    data["figures"] = {"requested": True, "files": {"fig7": "figures/fig7.pdf"}, "fig7_runs": ["q-spline"]}
    block = render._figures(data, fig7=True)
    assert r"Not drawn, as they stopped before the end time (Table~\ref{tab:runs}): double-b-spline (unstable at " \
           r"step 12, $t = 0.036$)." in block
    data["shocktube"]["runs"] = [_run("q-spline", "unstable")]
    data["figures"] = {"requested": True, "files": {}, "fig7_runs": []}
    assert "no run reached the end time" in render._figures(data, fig7=True)


def test_prose_typesets_the_datas_notation():
    assert render.prose("rho(l1, density L1) = 0.6 when l1's is larger") == (
        r"$\rho$($l_1$, density $L_1$) = 0.6 when $l_1$'s is larger")
    assert render.prose("max |N(u = d/2, alpha)| <= 1e-12; 8.52e-05") == (
        r"max $|N(u = d/2, \alpha)|$ $\le$ $10^{-12}$; $8.52 \times 10^{-5}$")
    assert render.prose("dW/dq(0+) and W'(0+)/alpha, sigma_1, C^k, |exact|") == (
        r"$\mathrm{d}W/\mathrm{d}q(0^+)$ and $W'(0^+)$/$\alpha$, $\sigma_{1}$, $C^k$, $|\text{exact}|$")
    assert render.prose("'1/X, 2' 50% a&b t_end --shocktube") == r"`1/X, 2' 50\% a\&b t\_end -{}-shocktube"


def test_latex_errors_are_parsed_and_no_pdf_is_left(tmp_path):
    tex = tmp_path / "report.tex"
    tex.write_text("\\documentclass{article}\\begin{document}\n\\undefinedmacro\n\\end{document}\n")
    outcome = pdf.compile_pdf(tex, tmp_path)
    assert outcome.pdf is None and not (tmp_path / "report.pdf").exists()
    assert outcome.errors and outcome.errors[0].startswith("Undefined control sequence")
    assert "l.2" in outcome.errors[0] and outcome.message.startswith("error: LaTeX failed")


def test_without_latex_one_line_says_how(tmp_path, monkeypatch):
    monkeypatch.setattr(pdf.shutil, "which", lambda name: None)
    outcome = pdf.compile_pdf(tmp_path / "report.tex", tmp_path)
    assert outcome.pdf is None and "apt-get install texlive-latex-recommended latexmk" in outcome.message
    assert "\n" not in outcome.message


def test_escape_and_numbers():
    assert render.escape("a_b & 50% $x$ #1 {y} ~^\\ --shocktube 'q'") == (
        r"a\_b \& 50\% \$x\$ \#1 \{y\} \textasciitilde{}\textasciicircum{}\textbackslash{} -{}-shocktube `q'")
    assert render.num(0.011351) == "0.01135"
    assert render.num(0.000123456) == r"1.235 \times 10^{-4}"
    assert render.num(12000.0) == r"1.200 \times 10^{4}"
    assert render.num(None) == r"\text{--}" and render.num(0.0) == "0" and render.num(float("inf")) == r"\infty"


def test_template_markers_match_the_blocks(ten):
    text = render.template()
    assert set(render._MARKER.findall(text)) == set(render.blocks(ten))
    with pytest.raises(ValueError, match="without blocks"):
        render.fill("%%NOPE%%\n", {})
