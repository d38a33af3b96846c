"""Kernel files: a kernel shared as TOML text.

Example::

    name = "Wendland C2 (1D)"
    id = "my-wendland"            # optional; derived from the name otherwise
    support = 2                   # or "inf"
    w = "Piecewise(((1 - q/2)**3*(3*q/2 + 1), q < 2), (0, True))"
    normalise = true              # optional: multiply by the exact sigma_1
    references = ["Wendland (1995)"]

    [design]                      # optional: how the kernel was made (kernelsym design writes it)
    family = "w(q) = ... on [0, 2)"

The expression is parsed by :mod:`kernelsym.parse` (never ``eval``-ed). This module
parses text (:func:`loads`) and reads files (:func:`read`); every value's type is checked
(TOML's own types, :mod:`tomllib`), so ``normalise = "false"`` is an error, not true;
:func:`dumps` writes the text of a kernel file (``kernelsym design``).
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

from kernelsym.analysis.normalise import normalised
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel

_KEYS = {"name", "id", "support", "w", "normalise", "references", "design"}
_MAX_BYTES = 1_000_000


def _text(data: dict, key: str, source: str, required: bool = True) -> str | None:
    """A TOML string value: present (when required), a string, non-empty, one line without control characters."""
    if key not in data:
        if required:
            raise KernelError(f"{source}: missing key {key!r} (a kernel file needs name, support and w)")
        return None
    value = data[key]
    if not isinstance(value, str):
        raise KernelError(f"{source}: {key!r} must be a string in quotes, got {type(value).__name__} {value!r}")
    if not value.strip():
        raise KernelError(f"{source}: {key!r} is empty")
    bad = next((c for c in value if ord(c) < 32 or ord(c) == 127), None)
    if bad is not None and not (key == "w" and bad in "\t\n\r"):
        raise KernelError(f"{source}: {key!r} holds the control character {bad!r}: remove it")
    return value


def _support(data: dict, source: str) -> str:
    """``support``: a finite positive number, or the string "inf" (TOML's inf is refused: say "inf")."""
    if "support" not in data:
        raise KernelError(f"{source}: missing key 'support' (a kernel file needs name, support and w)")
    value = data["support"]
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise KernelError(f"{source}: 'support' must be a number or \"inf\", got {type(value).__name__}")
    if isinstance(value, float) and not math.isfinite(value):
        raise KernelError(f"{source}: 'support' = {value!r} is not a finite number (1e400 overflows to inf): "
                          "give a number such as 2, or the string \"inf\" for infinite support")
    return value if isinstance(value, str) else repr(value) if isinstance(value, float) else str(value)


def _references(data: dict, source: str) -> tuple[str, ...]:
    refs = data.get("references", [])
    if isinstance(refs, str):
        refs = [refs]
    if not isinstance(refs, list) or not all(isinstance(r, str) for r in refs):
        raise KernelError(f"{source}: 'references' must be a list of strings")
    return tuple(refs)


def _design(data: dict, source: str) -> tuple[tuple[str, str], ...]:
    """The optional ``[design]`` table (how a designed kernel was made) as (key, text) pairs."""
    design = data.get("design", {})
    if not isinstance(design, dict) or not all(isinstance(v, str) for v in design.values()):
        raise KernelError(f"{source}: [design] must be a table of strings (key = \"text\")")
    return tuple(design.items())


def loads(text: str, source: str = "<kernel file>") -> Kernel:
    """The :class:`Kernel` described by the TOML ``text``; every value type-checked (one-line KernelError)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise KernelError(f"{source}: not valid TOML ({' '.join(str(exc).split())})") from None
    unknown = set(data) - _KEYS
    if unknown:
        raise KernelError(f"{source}: unknown key(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(_KEYS))}")
    name, w = _text(data, "name", source), _text(data, "w", source)
    support = _support(data, source)
    kernel_id = _text(data, "id", source, required=False)
    normalise = data.get("normalise", False)
    if not isinstance(normalise, bool):
        raise KernelError(f"{source}: 'normalise' must be true or false (without quotes), got {normalise!r}")
    kernel = Kernel.from_expression(w, support, name=name, id=kernel_id, references=_references(data, source),
                                    provenance=_design(data, source))
    return normalised(kernel, 1) if normalise else kernel


def read(path: str | Path) -> Kernel:
    """The kernel of the file ``path`` (UTF-8 TOML); KernelError when it cannot be read or is not UTF-8."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(_MAX_BYTES + 1)
    except OSError as exc:
        raise KernelError(f"cannot read kernel file {str(path)!r}: {exc.strerror or exc}") from None
    if len(raw) > _MAX_BYTES:
        raise KernelError(f"kernel file {str(path)!r} is over {_MAX_BYTES // 1000} kB: a kernel file is a few lines")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KernelError(f"kernel file {str(path)!r} is not UTF-8 text (byte {exc.start}): save it as UTF-8") from None
    return loads(text, source=str(path))


def _string(text: str) -> str:
    """A TOML basic string (JSON's escapes are TOML's for these characters)."""
    return json.dumps(str(text), ensure_ascii=False)


def dumps(name: str, support: str, w: str, normalise: bool = True, id: str | None = None, references=(),
          design=()) -> str:
    """The TOML text of a kernel file that :func:`loads` reads back; ``design`` is (key, text) pairs."""
    lines = [f"name = {_string(name)}"]
    if id is not None:
        lines.append(f"id = {_string(id)}")
    lines += [f"support = {_string(support)}", f"w = {_string(w)}", f"normalise = {'true' if normalise else 'false'}"]
    if references:
        lines.append(f"references = [{', '.join(_string(r) for r in references)}]")
    if design:
        lines += ["", "[design]"] + [f"{key} = {_string(text)}" for key, text in design]
    return "\n".join(lines) + "\n"
