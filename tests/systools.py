"""System tools some tests need (LaTeX, gfortran, a C compiler).

A test that needs one calls :func:`require`: where the tool is missing the test is skipped with the
reason, except when ``KERNELSYM_REQUIRE_TOOLS=1`` is set (``.ci/run`` sets it after installing the
tools), where a missing tool is a failure.
"""

from __future__ import annotations

import os
import shutil

import pytest


def require(*alternatives: str) -> str:
    """The path of the first of ``alternatives`` found on PATH; skip (or fail under CI) when none is."""
    for name in alternatives:
        path = shutil.which(name)
        if path:
            return path
    reason = f"needs {' or '.join(alternatives)} on PATH"
    if os.environ.get("KERNELSYM_REQUIRE_TOOLS") == "1":
        pytest.fail(f"{reason} (KERNELSYM_REQUIRE_TOOLS=1: .ci/run installs it)")
    pytest.skip(reason)
