"""``kernelsym report``: golden .tex, determinism, claims from data, user kernels, failures, PDF, helpers."""

import copy
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from systools import require

from kernelsym import catalogue
from kernelsym.cli import main
from kernelsym.report import claims, make_report, pdf, render
from kernelsym.report import data as D

GOLDEN = Path(__file__).parent / "golden" / "report_small.tex"
SMALL = ["report", "b-spline", "quadric-1", "--shocktube", "b-spline", "--particles", "400", "--no-pdf", "--no-2d3d",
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
    # the shock-tube kernel in full (three time steps), every other kernel at the scene's time step (main conclusion)
    assert [(r["kernel"], r["full"]) for r in data["shocktube"]["runs"]] == [("b-spline", True), ("quadric-1", False)]
    assert len(data["shocktube"]["runs"][0]["probes"]) == 2 and data["shocktube"]["runs"][1]["probes"] == []
    run = data["shocktube"]["runs"][0]
    assert run["status"] == "ok" and 0.2 < run["shock_position"] < 0.25
    assert set(run["errors"]) == {"density", "pressure", "velocity", "energy"}
    assert set(data["timing"]) >= {"analysis", "criteria", "shocktube", "render", "total"}
    assert "compile_s" not in tex and "step_s" not in tex and "per_kernel" not in tex  # timings stay out
    quadric = data["kernels"][1]["analysis"]
    assert quadric["dwdq_at_0"]["exact"] == "-3/4" and quadric["criterion2"] is False
    assert r"$- \frac{3}{4}$" in tex  # exact dW/dq(0) of Quadric 1, typeset by SymPy
    assert r"\begin{cases}" in tex and r"\frac{\left(2 - q\right)^{3}}{6}" in tex
    # the measured cost lives beside the .tex, which stays deterministic
    assert r"\kscost{b-spline}" in tex and r"\InputIfFileExists{report-timing.tex}" in tex
    assert r"kscost@b-spline\endcsname{" in (small[0] / "report-timing.tex").read_text()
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
    # Table 1, sigma_d, moments, properties, companions, criteria
    assert tex.count(r"Wendland test \textit{(user)}") == 6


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
    monkeypatch.setattr("kernelsym.report._start_shocktubes", lambda *a, **k: None)  # in-process: the lambda stays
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
    assert code == 4  # written, but a section failed (kernelsym.cli.report: EXIT_INCOMPLETE)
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
    require("latexmk", "pdflatex")
    files = make_report([catalogue.get("b-spline")], [catalogue.get("b-spline")], tmp_path, warn=lambda x: None)
    assert files.pdf == tmp_path / "report.pdf" and files.data["output"]["errors"] == []
    names = set(files.data["figures"]["files"])
    assert {"fig2", "fig3", "fig4", "fig5", "fig6", "fig7"} <= names
    assert all((tmp_path / p).exists() for p in files.data["figures"]["files"].values())
    assert r"\includegraphics" in files.tex.read_text()
    pages = files.data["output"]["pages"]
    assert 7 <= pages <= 26  # the claims with their evidence, robustness and causes; one float page per section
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
    # an option is set as code (a copied --json stays --json: the template turns off the tt ligatures)
    assert render.prose("'1/X, 2' 50% a&b t_end --shocktube") == (
        r"`1/X, 2' 50\% a\&b $t_{\mathrm{end}}$ \texttt{-{}-{}shocktube}")
    # M and N are the criteria's symbols; a longer subscript is upright (no "N\_Eq10", "f\_exact")
    assert render.prose("M - 1 and N_Eq10 = alpha N; M(0, 2) but M4") == (
        r"$M - 1$ and $N_{\mathrm{Eq10}}$ = $\alpha$ $N$; $M(0, 2)$ but M4")
    assert render.prose("|f - f_exact|") == r"$|f - f_{\mathrm{exact}}|$"


def test_latex_errors_are_parsed_and_no_pdf_is_left(tmp_path):
    require("latexmk", "pdflatex")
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


# -- issue 10: provenance, manifest, scene criteria, evidence, conventions, claims that flip with their data ------

def test_provenance_is_in_the_json_and_on_the_title_page(tmp_path, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    argv = ["report", "b-spline", "--shocktube", "none", "--no-pdf", "--no-figures", "--quiet", "--out", str(tmp_path)]
    assert main(argv) == 0
    data = json.loads((tmp_path / "report.json").read_text())
    prov = data["provenance"]
    assert set(prov) <= {"version", "command", "commit", "date", "date_source"} and prov["version"] == "0.1.0"
    # without SOURCE_DATE_EPOCH the date is the commit's (deterministic for the same commit)
    # the commit is a hash, or (a wheel install, no checkout) a sentence that says why there is none: never null
    hashed = re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", prov["commit"]) is not None
    assert hashed or prov["commit"].startswith("not recorded: ")
    assert ("date" in prov) == hashed and prov.get("date_source") in (None, "commit")
    assert prov["command"] == "kernelsym " + " ".join(argv)
    tex = (tmp_path / "report.tex").read_text()
    assert render.escape(prov["command"]) in tex and "kernelsym 0.1.0" in tex
    assert r"Source paper: \emph{On criteria for smoothed particle hydrodynamics kernels in stable field}" in tex
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "86400")
    assert D.provenance("x")["date"] == "1970-01-02 00:00 UTC"
    assert D.provenance("x")["date_source"] == "SOURCE_DATE_EPOCH"
    # the summary first, then notation and conventions, before the claims that rely on them
    assert tex.index(r"\section*{Summary of findings}") < tex.index(r"\section{Notation and conventions}") < \
        tex.index(r"\section{The paper's claims")


def test_rerun_into_the_same_folder_removes_the_reports_own_stale_files(tmp_path):
    (tmp_path / "mine.txt").write_text("not the report's")
    stale = tmp_path / "figures" / "map-gone.png"
    stale.parent.mkdir()
    stale.write_text("old")
    (tmp_path / "report.pdf").write_text("old pdf")
    from kernelsym.report import manifest

    (tmp_path / manifest.NAME).write_text(manifest.text(["figures/map-gone.png", "report.pdf", "../outside.txt"]))
    (tmp_path.parent / "outside.txt").write_text("keep")
    files = make_report([catalogue.get("b-spline")], [], tmp_path, pdf=False, figures=False, warn=lambda x: None)
    assert not stale.exists() and not (tmp_path / "report.pdf").exists()
    assert not (tmp_path / "figures").exists()  # emptied by the removal
    assert (tmp_path / "mine.txt").exists() and (tmp_path.parent / "outside.txt").exists()
    assert sorted(files.data["manifest"]["removed"]) == ["figures/map-gone.png", "report.pdf"]
    assert manifest.read(tmp_path) == ["report-timing.tex", "report.json", "report.tex"] == \
        files.data["manifest"]["files"]


def test_report_json_has_scene_criteria_evidence_and_placements(small):
    data = json.loads((small[0] / "report.json").read_text())
    st = data["shocktube"]
    sc = st["scene_criteria"]["b-spline"]
    assert set(sc) == {"left", "right"} and {"alpha", "M", "N"} <= set(sc["left"])
    assert sc["left"]["alpha"] == pytest.approx(8.0) and sc["right"]["alpha"] == pytest.approx(2.0)
    assert abs(sc["right"]["M"] - 1.0) < 1e-14  # the B-spline is a partition of unity at integer alpha
    run = st["runs"][0]
    assert run["evidence"]["velocity_rms_at_rest"] < 2e-3 and run["regions"]["density"]["shock"]["count"] > 0
    pl = st["placements"]
    assert pl["paper"] == "liu" and set(pl["runs"]) == {"cell", "liu"}
    assert pl["runs"]["cell"]["density_L1"] == pytest.approx(9.858e-3, abs=5e-6)
    assert pl["runs"]["liu"]["density_L1"] == pytest.approx(9.564e-3, abs=5e-6)
    tex = (small[0] / "report.tex").read_text()
    assert r"\label{tab:scene}" in tex and r"\label{tab:evidence}" in tex and "Liu \\& Liu" in tex


def _evidence(rms, energy, right=0.0):
    return {"time": 0.15, "velocity_rms_at_rest": rms, "energy_error": energy,
            "undisturbed": {"left": {"density_error": 0.0}, "right": {"density_error": right}}}


def test_quadric2_verdict_rests_on_the_dt_independent_evidence(ten):
    runs = [_run("q-spline"), _run("quadric-1"), _run("quadric-2", density=0.135), _run("quartic")]
    for r in runs:
        r["evidence"] = _evidence(1e-3, 2e-6)
    runs[2]["evidence"] = _evidence(0.22, 1.3e-2, -0.2)
    data = copy.deepcopy(ten)
    data["shocktube"] = {"params": {}, "exact": {}, "runs": runs}
    c = next(c for c in claims.evaluate(data) if c["id"] == "quadric2-shock")
    assert c["verdict"] == claims.REPRODUCED and c["numbers"]["basis"] == "evidence" and c["numbers"]["noisy"]
    assert "-20.0%" in c["result"]
    runs[2]["evidence"] = _evidence(1.5e-3, 3e-6)  # far, but its gas at rest is quiet: partly
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.PARTLY
    runs[2]["errors"]["density"]["L1"] = 0.011  # and close to exact: not reproduced
    assert _with_runs(ten, runs)["quadric2-shock"] == claims.NOT


def test_quadric1_front_is_argued_from_the_scene_criteria(ten):
    runs = [_run("q-spline"), _run("quadric-1"), _run("quadric-2"), _run("quartic")]
    for r in runs:
        r["evidence"] = _evidence(1e-3, 2e-6, 0.001)
        r["scene_criteria"] = {"left": {"alpha": 8.0, "M": 1.0, "N": 0.0}, "right": {"alpha": 2.0, "M": 1.0, "N": 0.0}}
    runs[1]["scene_criteria"]["right"]["M"] = 33 / 32
    runs[1]["evidence"] = _evidence(2.4e-3, 4e-6, 0.0327)
    data = copy.deepcopy(ten)
    data["shocktube"] = {"params": {}, "exact": {}, "runs": runs}
    c = next(c for c in claims.evaluate(data) if c["id"] == "quadric1-front")
    # the observation and the paper's cause get separate verdicts: reproduced, but the cause (criterion 2) is not
    assert c["numbers"]["scene"]["explained_by_criterion1"] and "M(0, alpha) = 1.03125" in c["result"]
    assert c["verdict"] != claims.NOT and c["explanation"]["verdict"] == claims.NOT
    assert "criterion 1's at the scene's alpha" in c["explanation"]["result"]
    runs[1]["evidence"] = _evidence(2.4e-3, 4e-6, 0.0)  # the measured state no longer matches M(0, 2)
    data["shocktube"]["runs"] = runs
    c = next(c for c in claims.evaluate(data) if c["id"] == "quadric1-front")
    assert not c["numbers"]["scene"]["explained_by_criterion1"]
    assert "does not account for" in c["explanation"]["result"] and c["explanation"]["verdict"] == claims.UNCHECKABLE


def test_claim_9_against_the_exact_partitions_of_unity(ten):
    c = next(c for c in ten["claims"] if c["id"] == "flat-gaussian-qspline")
    assert c["verdict"] == claims.PARTLY  # B-spline, Double B-spline, Q-spline, Thrice are exact at alpha = 1
    assert set(c["numbers"]["exact_at_alpha_1"]) == {"b-spline", "double-b-spline", "q-spline", "thrice"}
    g = c["numbers"]["alpha_1"]["gaussian"]
    assert g["max_dev_M"] == pytest.approx(1.03e-4, rel=0.01) and g["max_abs_N"] == pytest.approx(6.5e-4, rel=0.01)
    changed = copy.deepcopy(ten)
    for e in changed["kernels"]:
        if e["id"] == "gaussian":
            e["criteria"]["alpha_1"] = {"alpha": 1.0, "max_dev_M": 0.0, "max_abs_N": 0.0}
    assert verdicts(claims.evaluate(changed))["flat-gaussian-qspline"] == claims.REPRODUCED


def test_claims_are_decided_under_both_N_conventions(ten):
    c = {x["id"]: x for x in ten["claims"]}
    assert all("convention" in x for x in ten["claims"])
    assert not any(x["convention"]["dependent"] for x in ten["claims"])  # measured: no verdict changes
    l2 = {e["id"]: e["criteria"] for e in ten["kernels"]}
    # but the order changes: Quadric 2 and Double B-spline swap places by l2
    assert l2["double-b-spline"]["l2"] > l2["quadric-2"]["l2"]
    assert l2["double-b-spline"]["eq10"]["l2"] < l2["quadric-2"]["eq10"]["l2"]
    assert c["l2-not-good"]["convention"]["result_eq10"] is not None
    changed = copy.deepcopy(ten)  # make Eq. 10's l2 put Quadric 2 first: best-kernels flips with the convention
    for e in changed["kernels"]:
        if e["id"] == "quadric-2":
            e["criteria"]["eq10"]["l2"] = 1e-9
    flipped = next(x for x in claims.evaluate(changed) if x["id"] == "best-kernels")
    assert flipped["verdict"] == claims.REPRODUCED and flipped["convention"]["dependent"]
    assert flipped["convention"]["verdict_eq10"] != claims.REPRODUCED
    assert r"\verdict{ok}{reproduced}*" in render.T.claims_table({"claims": [flipped]})


def test_claim_19_says_the_papers_premise_is_false(ten):
    runs = [_run("q-spline"), _run("quadric-1", density=0.0115), _run("quadric-2", density=0.135), _run("quartic")]
    c = _critical(ten, runs)
    assert c["numbers"]["premise_holds"] is False
    assert c["note"].startswith("The paper's premise, that Quadric 2 has the largest l1, is false here")
    changed = copy.deepcopy(ten)
    for e in changed["kernels"]:
        if e["id"] == "quadric-2":
            e["criteria"]["l1"] = 1.0
    c = _critical(changed, runs)
    assert c["numbers"]["premise_holds"] is True and "premise holds here" in c["note"]


def test_identities_reach_the_report(ten):
    assert ten["identities"] == [{"kernel": "quartic", "name": "Quartic", "kernel_source": "paper",
                                  "same_as": "wendland-c2-1d", "same_as_name": "Wendland C2 (1D)",
                                  "same_as_source": "catalogue", "factor": "5/8"}]
    assert "paper kernel Quartic (No.~8) is exactly Wendland C2 (1D) times" in render.blocks(ten)["IDENTITIES"]


def test_a_user_kernel_named_like_a_catalogue_kernel_is_told_apart(ten):
    data = copy.deepcopy(ten)
    data["identities"] = [{"kernel": "wendland-c2-1d", "name": "Wendland C2 (1D)", "kernel_source": "user",
                           "same_as": "wendland-c2-1d", "same_as_name": "Wendland C2 (1D)",
                           "same_as_source": "catalogue", "factor": "3/4"}]
    text = render.blocks(data)["IDENTITIES"]
    assert "the user kernel ``Wendland C2 (1D)'' is exactly the catalogue's Wendland C2 (1D) times" in text


# -- issue 23: the main conclusion, robustness, causes ------------------------------------------------------

def test_rank_test_against_scipy_and_the_exact_permutation_distribution():
    import itertools

    from scipy.stats import spearmanr

    from kernelsym.report.verdicts import rank_test

    x, y = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [2.0, 1.0, 4.0, 3.0, 6.0, 5.0]
    t = rank_test(x, y)
    assert t["rho"] == pytest.approx(spearmanr(x, y).statistic, abs=1e-12)
    exact = np.mean([claims.spearman(x, [y[i] for i in p]) >= t["rho"] - 1e-12
                     for p in itertools.permutations(range(6))])  # all 720 pairings
    assert t["p"] == pytest.approx(exact, abs=0.01)  # 9999 random pairings: standard error ~0.002
    assert t["ci"][0] <= t["rho"] <= t["ci"][1] and rank_test(x, y) == t  # fixed seeds: deterministic


def _all_runs(ten, density):
    return [{**_run(k, density=density[k]), "full": k in ("q-spline", "quadric-1", "quadric-2", "quartic")}
            for k in claims.PAPER]


def test_the_main_conclusion_is_tested_on_every_kernel(ten):
    l1 = {e["id"]: e["criteria"]["l1"] for e in ten["kernels"]}
    data = copy.deepcopy(ten)
    data["shocktube"] = {"params": {}, "exact": {"t_end": 0.15, "shock": 0.2227, "rarefaction_head": -0.1775,
                                                 "rarefaction_tail": -0.0563}, "runs": _all_runs(ten, l1)}
    c = next(c for c in claims.evaluate(data) if c["id"] == "criteria-dynamic")
    assert c["numbers"]["tests"]["l1"]["rho"] == pytest.approx(1.0) and c["numbers"]["tests"]["l1"]["p"] < 0.01
    assert c["verdict"] in (claims.REPRODUCED, claims.PARTLY)  # l2 orders the ten almost as l1 does
    data["shocktube"]["runs"] = _all_runs(ten, {k: 1.0 / v for k, v in l1.items()})  # the reverse order
    c = next(c for c in claims.evaluate(data) if c["id"] == "criteria-dynamic")
    assert c["verdict"] == claims.NOT and c["numbers"]["tests"]["l1"]["rho"] == pytest.approx(-1.0)
    assert set(c["evidence"]) == {"fig:scatter", "tab:takeaway"}


def test_verdicts_are_shown_on_coarser_grids_and_thresholds(ten):
    c = {x["id"]: x for x in ten["claims"]}
    # the paper's claim that Quadric 2 has the largest l1: checked again at grid steps 0.05 and 0.1, still false
    assert c["quadric2-l1"]["robustness"]["grid"] == [{"step": 0.05, "verdict": claims.NOT},
                                                      {"step": 0.1, "verdict": claims.NOT}]
    t = {(x["name"], x["factor"]): x["verdict"] for x in c["worst-N-interior"]["robustness"]["thresholds"]}
    assert set(t) == {("TIE", 0.5), ("TIE", 2.0), ("HALF", 0.5), ("HALF", 2.0)}
    assert claims.claims_criteria.HALF == 0.5  # put back after the check
    tex = render.blocks(ten)["CLAIMS_DETAIL"]
    assert r"\claimpart{Robustness}" in tex and r"\claimpart{Decided by}{Table~\ref{tab:criteria}" in tex


def test_quadric2_far_and_higher_order_are_decided(ten):
    c = {x["id"]: x for x in ten["claims"]}
    far = c["quadric2-far"]
    assert far["verdict"] == claims.PARTLY  # furthest of the 8 passing criterion 2, not of all ten
    assert far["numbers"]["M at alpha = 1.2"]["place_among_8"] == 1 and far["numbers"]["M at alpha = 1.2"]["place"] == 3
    order = c["higher-order-stable"]
    assert order["verdict"] in claims.VERDICTS and "lattice" in order["numbers"]["tests"]
    assert -1 <= order["numbers"]["tests"]["lattice"]["rho"] <= 1
