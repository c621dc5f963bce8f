"""One figure style for every notebook, and one way to draw the preprint's values.

``use()`` applies ``glaudit.mplstyle`` (Okabe-Ito colour-blind-safe palette, sizes readable at
a journal's column width). The preprint's numbers are always drawn with
:func:`preprint_marker`: a black ``x``, labelled "preprint", so that a reader finds them the
same way in every figure. Axis labels carry units (the notebooks write them as "name (unit)").
"""
from __future__ import annotations

from pathlib import Path

STYLE = Path(__file__).with_name("glaudit.mplstyle")
#: Okabe-Ito colours, in the style's cycle order.
COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")
PREPRINT = {"marker": "x", "color": "k", "markersize": 8, "linestyle": "none",
            "markeredgewidth": 1.6}


def use() -> None:
    """Apply the glaudit style to matplotlib (idempotent)."""
    import matplotlib.pyplot as plt

    plt.style.use(str(STYLE))


def preprint_marker(ax, x, y, *, label: str | None = "preprint", **kw):
    """Draw preprint value(s) at (x, y) the same way in every figure; the label is added once
    per axes."""
    have = set(ax.get_legend_handles_labels()[1])
    style = {**PREPRINT, **kw}
    return ax.plot(x, y, label=None if (label is None or label in have) else label, **style)
