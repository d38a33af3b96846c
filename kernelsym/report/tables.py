"""The report's LaTeX tables, each built from the data (:mod:`kernelsym.report.data`) for one template block.

Table 1 of the paper regenerated (the kernels and criterion 2, Eq. 8), the normalisation (Eq. 1),
the moments and error order (Eq. 3), the kernels' properties, criteria 1 and 3 (l1, l2 of Eqs. 11-12),
the shock-tube runs of Sect. 5, the claims and the versions. Every table is a ``longtable`` (one row
per kernel, claim or run); a kernel whose section failed keeps its row, with the failure in it.
"""

from __future__ import annotations

from kernelsym.report.latex import VERDICT_COLOUR, escape, expr, m, num, prose, value


def _label(e: dict) -> str:
    """A kernel's table label: its Table 1 number; U for a user kernel, C for another catalogue kernel."""
    return str(e["number"]) if e["source"] == "paper" else ("U" if e["source"] == "user" else "C")


def _name(e: dict) -> str:
    return escape(e["name"]) + (r" \textit{(user)}" if e["source"] == "user" else "")


def _failure(e: dict, *stages: str) -> str | None:
    msgs = [f["message"] for f in e["failures"] if f["stage"] in stages]
    return "; ".join(msgs) if msgs else None


def _failed_cell(message: str, columns: int) -> str:
    return rf"\multicolumn{{{columns}}}{{L{{0.6\linewidth}}}}{{\textcolor{{bad}}{{failed:}} {escape(message)}}}"


def _rows(rows: list[list[str]], gap: str = "") -> str:
    """Table rows; ``gap`` (e.g. ``0.6ex``) adds that space between rows (tall cells: Table 1)."""
    sep = f"\n\\addlinespace[{gap}]\n" if gap else "\n"
    return sep.join(" & ".join(r) + r" \\" for r in rows)


def _longtable(spec: str, header: list[str], rows: list[list[str]], caption: str | None = None,
               gap: str = "", colsep: str = "") -> str:
    """A ``longtable`` (header repeated on each page); ``colsep`` narrows ``\\tabcolsep`` for a wide table."""
    head = " & ".join(header) + r" \\"
    cap = rf"\caption{{{caption}}}\\" + "\n" if caption else ""
    table = (f"\\begin{{longtable}}{{{spec}}}\n{cap}\\toprule\n{head}\n\\midrule\n\\endhead\n\\bottomrule\n"
             f"\\endfoot\n{_rows(rows, gap)}\n\\end{{longtable}}\n")
    return f"{{\\setlength{{\\tabcolsep}}{{{colsep}}}\n{table}}}\n" if colsep else table


def _yes(flag, extra: str = "") -> str:
    if flag is None:
        return "--"
    return (r"\textcolor{ok}{yes}" if flag else r"\textcolor{bad}{no}") + extra


def _cases(analysis: dict) -> str:
    """W(q) per piece with its interval (a ``cases`` environment), zero beyond a compact support."""
    pieces = analysis["pieces"]
    lines = []
    for p in pieces:
        hi = "" if p["hi"] == "oo" else rf" < {expr(p['hi'])}"
        lines.append(rf"{expr(p['w'])}, & {expr(p['lo'])} \le q{hi}")
    if analysis["compact"]:
        lines.append(rf"0, & q \ge {expr(analysis['support_exact'])}")
    if len(lines) == 1:
        return r"\fit{$\displaystyle " + lines[0].replace("&", r"\quad") + "$}"
    return r"\fit{$\displaystyle \begin{cases}" + r" \\[0.6ex] ".join(lines) + r"\end{cases}$}"


def _per_kernel(data: dict, spec: str, header: list[str], cells, caption: str, gap: str = "") -> str:
    """One row per kernel: its number, its name, then ``cells(entry, analysis)``.

    A kernel without an analysis gets its failure across the columns ``cells`` would fill.
    """
    rows = []
    for e in data["kernels"]:
        a = e["analysis"]
        if a is None:
            rest = [_failed_cell(_failure(e, "analysis") or "no analysis", len(header) - 2)]
        else:
            rest = cells(e, a)
        rows.append([_label(e), _name(e), *rest])
    return _longtable(spec, header, rows, caption, gap)


# -- the blocks -----------------------------------------------------------------------------------

def claims_table(data: dict) -> str:
    rows = [[str(i), prose(c["claim"]), escape(c["where"]),
             rf"\textcolor{{{VERDICT_COLOUR[c['verdict']]}}}{{\textbf{{{c['verdict']}}}}}"]
            for i, c in enumerate(data["claims"], start=1)]
    return _longtable(r"@{}r L{9.9cm} L{3.0cm} L{2.7cm}@{}", ["", "Claim (paper)", "Where", "Verdict"], rows,
                      "The paper's claims and the verdicts of this computation (details below).")


def table1(data: dict) -> str:
    return _per_kernel(data, r"@{}r L{2.4cm} L{8.0cm} L{3.4cm} l@{}",
                       ["No.", "Name", r"$W(q)$, $q = r/h$ ($h = 1$)", r"$\mathrm{d}W/\mathrm{d}q(0^+)$", "Crit.~2"],
                       lambda e, a: [_cases(a), value(a["dwdq_at_0"], newline=True), _yes(a["criterion2"])],
                       "Table 1 of the paper regenerated: the kernels and criterion 2, Eq.~(8).", gap="0.3ex")


def _sigma(s: dict) -> str:
    if not s.get("normalisable", True):
        return r"\textit{not normalisable}"
    return rf"\fit{{{value(s)}}}"


def normalisation(data: dict) -> str:
    table = _per_kernel(data, r"@{}r L{2.4cm} L{2.0cm} L{2.0cm} L{4.1cm} L{4.1cm}@{}",
                        ["No.", "Name", r"$\int w\,\mathrm{d}x$", r"$\sigma_1$", r"$\sigma_2$", r"$\sigma_3$"],
                        lambda e, a: [rf"\fit{{{value(a['normalisation'])}}}",
                                      *(_sigma(a["sigma"][d]) for d in ("1", "2", "3"))],
                        r"Normalisation, Eq.~(1): the integral of $W$ as given (1D); $\sigma_d$ in 1, 2, 3 dimensions.")
    notes = [f"{escape(e['name'])}, {d}D: {escape(e['analysis']['sigma'][d]['reason'])}" for e in data["kernels"]
             if e["analysis"] for d in ("1", "2", "3") if not e["analysis"]["sigma"][d].get("normalisable", True)]
    return table + ("\n".join(r"\noindent " + n + r"\par" for n in notes) + "\n" if notes else "")


def _verdict(v: dict) -> str:
    """positivity / monotonicity: yes, or no with the counterexample q; * when decided numerically."""
    star = "*" if v["numeric"] else ""
    if v["holds"]:
        return _yes(True, star)
    where = "" if v["counterexample"] is None else rf" ($q = {num(v['counterexample'], 3)}$)"
    return _yes(False, star + where)


def _fourier(f: dict | None) -> list[str]:
    """Per dimension: yes, or no with the minimum of the transform relative to its value at k = 0."""
    if not f:
        return ["--"] * 3
    return ["--" if "error" in f[d] else _yes(f[d]["nonnegative"], "" if f[d]["nonnegative"] else
                                              rf" (${num(f[d]['min'], 2)}$)") for d in ("1", "2", "3")]


def _smoothness(k) -> str:
    return r"$C^\infty$\textsuperscript{a}" if k is None else ("discontinuous" if k < 0 else f"$C^{{{k}}}$")


def moments(data: dict) -> str:
    return _per_kernel(data, r"@{}r L{2.4cm} L{5.8cm} L{5.8cm} l@{}",
                       ["No.", "Name", r"$\int x^2 W\,\mathrm{d}x$", r"$\int x^4 W\,\mathrm{d}x$", "Eq.~(3)"],
                       lambda e, a: [*(rf"\fit{{{value(a['moments'][k])}}}" for k in ("2", "4")),
                                     rf"$O(h^{{{a['error_order']}}})$"],
                       "Second and fourth moments (1D, $h = 1$) and the order of the function estimate's error.")


def properties(data: dict) -> str:
    return _per_kernel(data, r"@{}r L{2.4cm} c L{1.4cm} L{2.2cm} L{2.3cm} L{2.3cm} L{2.3cm}@{}",
                       ["No.", "Name", "Class", r"$W \ge 0$", r"$W' \le 0$", r"$\hat W_1 \ge 0$",
                        r"$\hat W_2 \ge 0$", r"$\hat W_3 \ge 0$"],
                       lambda e, a: [_smoothness(a["continuity_class"]), _verdict(a["positive"]),
                                     _verdict(a["monotone"]), *_fourier(e["fourier"])],
                       "Continuity class, positivity, monotonicity and the sign of the Fourier transform.")


def _at(u, alpha) -> str:
    return rf"$({u:g}, {alpha:g})$"


def criteria(data: dict) -> str:
    by_id = {e["id"]: e for e in data["kernels"]}
    ranks2 = {r["kernel"]: r["rank"] for r in data["rankings"]["l2"]}
    rows = []
    for r in data["rankings"]["l1"]:
        e = by_id[r["kernel"]]
        c = e["criteria"]
        wm, wn = c["worst_M"], c["worst_N"]
        rows.append([str(r["rank"]), _label(e), _name(e) + ("*" if c["normalised_for_criteria"] else ""), m(c["l1"]),
                     f"{m(c['l2'])} ({ranks2[e['id']]})", f"{m(wm['M'] - 1.0)} at {_at(wm['u'], wm['alpha'])}",
                     f"{m(wn['N'])} at {_at(wn['u'], wn['alpha'])}"])
    failed = [e for e in data["kernels"] if e["criteria"] is None]
    rows += [["--", _label(e), _name(e), _failed_cell(_failure(e, "criteria", "analysis") or "not computed", 4)]
             for e in failed]
    out = _longtable(r"@{}r r L{2.3cm} l l l l@{}",
                     ["Rank", "No.", "Name", "$l_1$", "$l_2$ (rank)", r"worst $M - 1$ at $(u/d, \alpha)$",
                      r"worst $N$ at $(u/d, \alpha)$"], rows,
                     r"Criteria 1 and 3: $l_1$, $l_2$ (Eqs.~11--12) and the worst $M - 1$ and $N$ on the grid.",
                     colsep="4pt")
    if any(e["criteria"] and e["criteria"]["normalised_for_criteria"] for e in data["kernels"]):
        out += r"\noindent * normalised for the criteria with its exact $\sigma_1$.\par" + "\n"
    return out


def _status(r: dict) -> str:
    if r["status"] == "ok":
        return r"\textcolor{ok}{stable}"
    if r["status"] == "unstable":
        f = r["failure"]
        return (rf"\textcolor{{bad}}{{unstable}} at step {f['step']} ($t = {num(f['time'], 3)}$), particle "
                rf"{f['particle']}: {escape(f['reason'])}")
    return rf"\textcolor{{bad}}{{failed}}: {escape(r['message'])}"


def _probes(r: dict) -> str:
    """Status of the run at the other time steps: 'stable' or 'unstable (step n)' each."""
    words = []
    for p in r.get("probes") or []:
        if p["status"] == "ok":
            words.append(r"\textcolor{ok}{stable}")
        elif p["status"] == "unstable":
            words.append(rf"\textcolor{{bad}}{{unstable}} (step {p['failure']['step']})")
        else:
            words.append(r"\textcolor{bad}{failed}")
    return ", ".join(words) or "--"


def shocktube(data: dict) -> str:
    st = data["shocktube"]
    if st is None:
        return r"\noindent\textit{No shock-tube runs were requested.}\par" + "\n"
    p, x = st["params"], st["exact"]
    intro = (rf"\noindent {p['particles']} particles, $h = {num(p['h'])}$, $\Delta t = {num(p['dt'])}$, "
             rf"{p.get('steps', '--')} steps to $t = {num(p['t_end'])}$, $\gamma = {num(p['gamma'])}$. Exact solution "
             rf"(Riemann): $p^* = {num(x['p_star'])}$, $u^* = {num(x['u_star'])}$, rarefaction from "
             rf"$x = {num(x['rarefaction_head'])}$ to ${num(x['rarefaction_tail'])}$, contact at "
             rf"${num(x['contact'])}$, shock at $x = {num(x['shock'])}$.\par" + "\n")
    runs = st["runs"]
    status = _longtable(r"@{}L{2.6cm} L{7.4cm} L{3.0cm} l@{}", ["Kernel", "Status", r"at $\Delta t/2$, $2\Delta t$",
                                                               "Shock at"],
                        [[escape(r["name"]), _status(r), _probes(r), m(r["shock_position"])] for r in runs],
                        r"Shock-tube runs: status, the same run at half and twice the time step (same end time), "
                        r"and the measured shock position.\label{tab:runs}")
    rows = []
    for r in runs:
        if r["status"] != "ok":
            rows.append([escape(r["name"]), r"\multicolumn{5}{l}{no error norms: the run did not finish}"])
            continue
        for i, f in enumerate(("density", "pressure", "velocity", "energy")):
            err = r["errors"][f]
            rel = (r["relative_L1"] or {}).get(f)
            rows.append([escape(r["name"]) if i == 0 else "", f, m(err["L1"]), m(err["L2"]), m(err["Linf"]),
                         "--" if rel is None else rf"${num(100 * rel, 3)}\,\%$"])
    window = p.get("window", [-0.4, 0.4])
    errors = _longtable(r"@{}L{2.6cm} l l l l l@{}", ["Kernel", "Field", "$L_1$", "$L_2$", r"$L_\infty$",
                                                    r"$L_1/\overline{|f|}$"], rows,
                        rf"Errors against the exact solution over $[{num(window[0])}, {num(window[1])}]$.")
    return intro + status + errors


def versions(data: dict) -> str:
    rows = [[escape(k), r"\texttt{" + escape(v) + "}"] for k, v in data["versions"].items()]
    return "\\begin{tabular}{@{}ll@{}}\n\\toprule\n" + _rows(rows) + "\n\\bottomrule\n\\end{tabular}\n"
