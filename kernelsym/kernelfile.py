"""Kernel files: a kernel shared as TOML text.

Example::

    name = "Wendland C2 (1D)"
    id = "my-wendland"            # optional; derived from the name otherwise
    support = 2                   # or "inf"
    w = "Piecewise(((1 - q/2)**3*(3*q/2 + 1), q < 2), (0, True))"
    normalise = true              # optional: multiply by the exact sigma_1
    references = ["Wendland (1995)"]

The expression is parsed by :mod:`kernelsym.parse` (never ``eval``-ed). This module
parses text; reading the file is the caller's job.
"""

from __future__ import annotations

import tomllib

from kernelsym.analysis.normalise import normalised
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel

_KEYS = {"name", "id", "support", "w", "normalise", "references"}


def loads(text: str, source: str = "<kernel file>") -> Kernel:
    """The :class:`Kernel` described by the TOML ``text``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise KernelError(f"{source}: not valid TOML ({exc})") from None
    unknown = set(data) - _KEYS
    if unknown:
        raise KernelError(f"{source}: unknown key(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(_KEYS))}")
    for key in ("name", "support", "w"):
        if key not in data:
            raise KernelError(f"{source}: missing key {key!r} (a kernel file needs name, support and w)")
    if not isinstance(data["w"], str) or not isinstance(data["name"], str):
        raise KernelError(f"{source}: 'name' and 'w' must be strings")
    support = data["support"]
    if isinstance(support, bool) or not isinstance(support, (int, float, str)):
        raise KernelError(f"{source}: 'support' must be a number or \"inf\"")
    refs = data.get("references", [])
    if isinstance(refs, str):
        refs = [refs]
    if not all(isinstance(r, str) for r in refs):
        raise KernelError(f"{source}: 'references' must be a list of strings")
    kernel = Kernel.from_expression(data["w"], str(support), name=data["name"], id=data.get("id"),
                                    references=tuple(refs))
    return normalised(kernel, 1) if data.get("normalise", False) else kernel
