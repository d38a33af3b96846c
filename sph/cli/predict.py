"""``sph predict``: do the criteria (l1, l2) predict the shock-tube density error? (Spearman's rho)"""

from __future__ import annotations

from kernelsym.cli.common import EXIT_OK, add_json_argument, add_kernel_arguments, emit_json, table
from sph.cli.sweep import kernels_from

HELP = "rank correlation (Spearman) of the criteria l1, l2 with the paper-scene density error, over kernels"


def add_arguments(parser) -> None:
    parser.add_argument("--kernels", metavar="A,B,C", help="catalogue ids (default: every catalogue kernel)")
    add_kernel_arguments(parser, many=False)
    add_json_argument(parser)
    parser.add_argument("--out", metavar="DIR", help="write predict.json and predict.png there")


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
    from sph.predict import predict

    data = predict(kernels_from(args, catalogue.ids()))
    if args.out:
        from pathlib import Path

        from kernelsym.cli.common import dumps, write_atomic
        from sph import charts

        write_atomic(Path(args.out) / "predict.json", dumps(data))
        charts.predict(data, Path(args.out) / "predict.png")
    emit_json(data, args.json)
    if args.json != "-":
        print(_human(data))
    return EXIT_OK
