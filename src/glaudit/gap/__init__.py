"""Sim-to-real gap diagnosis: effects registry, twins with withheld effects, and diagnosis.

* :mod:`glaudit.gap.effects` — the named effects (``glaudit effects``);
* :mod:`glaudit.gap.cells` — residual cells: where the gap lies;
* :mod:`glaudit.gap.noise` — the measurement-noise model;
* :mod:`glaudit.gap.twin` — synthetic logs with known effects (``glaudit twin``);
* :mod:`glaudit.gap.diagnose` — which effect, and how far the gap shrinks (``glaudit diagnose``);
* :mod:`glaudit.gap.report` — ``diagnosis.json`` and its figures.
"""
