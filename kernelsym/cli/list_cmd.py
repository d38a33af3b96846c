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
             "reference": _reference(k), "references": list(k.references), "same_as": catalogue.same_as(k.id)}
            for k in catalogue.CATALOGUE]


def identity_notes() -> list[str]:
    """One line per pair of catalogue kernels that are the same function after normalisation."""
    from kernelsym import catalogue

    names = {k.id: k.name for k in catalogue.CATALOGUE}
    return [f"note: {names[a]} [{a}] is {names[b]} [{b}] times {c} (the same kernel after normalisation)"
            for a, b, c in catalogue.identities()]


def run(args) -> int:
    data = rows()
    if args.json is not None:
        emit_json(data, args.json)
    if args.json != "-":
        body = [[r["id"], r["number"] or "-", r["name"], r["support_exact"] if r["support"] is not None else "inf",
                 r["reference"]] for r in data]
        print(table(body, ["id", "no.", "name", "support", "reference"]))
        for line in identity_notes():
            print(line)
    return EXIT_OK
