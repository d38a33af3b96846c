"""``sph predict``: do the criteria (l1, l2) predict the shock-tube density error? (Spearman's rho)"""

from __future__ import annotations

from kernelsym.cli.common import table
from sph.cli.sweep import add_study_arguments, finish_study, kernels_from

HELP = "rank correlation (Spearman) of the criteria l1, l2 with the paper-scene density error, over kernels"


def add_arguments(parser) -> None:
    add_study_arguments(parser, "predict", "every catalogue kernel")


def _rho(value) -> str:
    return "undefined" if value is None else f"{value:+.3f}"


def _human(data: dict) -> str:
    rows = [[r["kernel"], f"{r['l1']:.3g}", f"{r['l2']:.3g}",
             f"{r['L1_density']:.4g}" if r["status"] == "ok" else
             f"{r['status']} (step {r['failure']['step']}: {r['failure']['reason']})",
             f"{r['rank_l1']:g}", f"{r['rank_l2']:g}", f"{r['rank_L1_density']:g}"] for r in data["kernels"]]
    rho = data["spearman"]
    verdict = {True: "yes", False: "no", None: "undefined"}[data["criterion1_more_predictive"]]
    return "\n".join([table(rows, ["kernel", "l1", "l2", "density L1", "rank l1", "rank l2", "rank L1"]), "",
                      f"Spearman rho(l1, L1) = {_rho(rho['l1'])}, rho(l2, L1) = {_rho(rho['l2'])}; "
                      f"|rho(l1)| > |rho(l2)| (criterion 1 more predictive): {verdict}",
                      f"({data['note']})"])


def run(args) -> int:
    from kernelsym import catalogue
    from sph.studies.predict import predict

    data = predict(kernels_from(args, catalogue.ids()))
    from sph import charts

    return finish_study(args, data, "predict", charts.predict, _human)
