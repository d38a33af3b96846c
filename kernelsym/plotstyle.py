"""One look for every figure: the report's font (Computer Modern) in text and mathematics.

The report is set in Latin Modern (LaTeX's ``lmodern``), the digital Computer Modern; its figures use
matplotlib's bundled Computer Modern (``cmr10`` for text, the ``cm`` mathtext set for formulae), so the
figures read in the document's font on every machine without a TeX installation. Used by the drawing
modules (:mod:`kernelsym.figures`, :mod:`sph.plotting`) around both drawing and saving, since matplotlib
resolves fonts when it draws.
"""

from __future__ import annotations

STYLE = {
    "font.family": "serif",
    "font.serif": ["cmr10"],
    "mathtext.fontset": "cm",
    "axes.formatter.use_mathtext": True,  # cmr10 lacks the minus and times signs: tick labels go through mathtext
    "axes.unicode_minus": False,
    "font.size": 10.0,
    "legend.fontsize": 9.0,
}


def style():
    """A context manager: matplotlib's rc parameters set to :data:`STYLE` inside it."""
    import matplotlib

    return matplotlib.rc_context(STYLE)
