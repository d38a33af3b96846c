"""``kernelsym list``: the catalogue, one row per kernel (Table 1 of the paper first)."""

from __future__ import annotations

from kernelsym.cli.common import EXIT_OK, add_json_argument, emit_json, table

HELP = "list the catalogue kernels (id, Table 1 number, name, support, reference)"


def add_arguments(parser) -> None:
    add_json_argument(parser)


def _reference(kernel) -> str:
    """The literature source where there is one besides the paper, else the paper."""
    return kernel.references[-1] if kernel.references else ""


def rows() -> list[dict]:
    """One plain-data row per catalogue kernel."""
    from kernelsym import catalogue

    return [{"id": k.id, "number": k.number, "name": k.name,
             "support": float(k.support) if k.compact else None, "support_exact": str(k.support),
             "reference": _reference(k), "references": list(k.references)} for k in catalogue.CATALOGUE]


def run(args) -> int:
    data = rows()
    if args.json is not None:
        emit_json(data, args.json)
    if args.json != "-":
        body = [[r["id"], r["number"] or "-", r["name"], r["support_exact"] if r["support"] is not None else "inf",
                 r["reference"]] for r in data]
        print(table(body, ["id", "no.", "name", "support", "reference"]))
    return EXIT_OK
