"""The files a report wrote into its directory, and the removal of its own stale ones on a rerun.

``report-manifest.json`` (in the report directory) lists, relative to it and sorted, every file the last
``kernelsym report`` wrote there: ``report.tex``, ``report.json``, ``report.pdf`` and ``report.log`` when
LaTeX ran, the figures. On a rerun into the same directory the files of the old manifest that the new run
did not write (e.g. the PDF of a run with LaTeX, rerun with ``--no-pdf``; a figure of a kernel no longer
selected) are removed; nothing else is touched: a file is removed only when the old manifest names it
and it lies inside the directory.
"""

from __future__ import annotations

import json
from pathlib import Path

NAME = "report-manifest.json"
FORMAT = "kernelsym-report-manifest/1"


def read(out_dir: Path) -> list[str]:
    """The files of the previous run's manifest (empty when there is none or it does not parse)."""
    try:
        data = json.loads((Path(out_dir) / NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    files = data.get("files") if isinstance(data, dict) else None
    return [f for f in files if isinstance(f, str)] if isinstance(files, list) else []


def relative(out_dir: Path, paths) -> list[str]:
    """``paths`` relative to ``out_dir`` (POSIX separators), sorted, without duplicates."""
    out_dir = Path(out_dir).resolve()
    return sorted({Path(p).resolve().relative_to(out_dir).as_posix() for p in paths})


def stale(out_dir: Path, old: list[str], new: list[str]) -> list[Path]:
    """The files of ``old`` not in ``new`` that exist inside ``out_dir`` (never outside it, never the manifest)."""
    root = Path(out_dir).resolve()
    out = []
    for name in sorted(set(old) - set(new) - {NAME}):
        path = (root / name).resolve()
        if path.is_file() and root in path.parents:
            out.append(path)
    return out


def text(files: list[str]) -> str:
    """The manifest's JSON text (deterministic)."""
    return json.dumps({"format": FORMAT, "files": sorted(files)}, indent=2) + "\n"
