"""Energy closure as evidence: which library effects, at their fitted magnitudes, make the
replay put in the daily energy the greenhouse logged.

Where a log measures daily lamp electricity or heating energy (grounded inputs,
:mod:`glaudit.data.grounding`), the diagnosis compares the *default* replay's daily energy with
it (:func:`glaudit.gap.window.energy_closure`) and says ``input_problem`` when it is off by more
than :data:`glaudit.gap.window.CLOSURE_LIMIT`. A replay that ventilates too little, say, loses
too little heat and so burns too little gas: the closure fails although every logged input is
right and the missing piece is a model effect. This study asks, of a diagnosed window, what
the closure becomes when the replay carries each candidate at the magnitude the diagnosis
fitted for it (alone, as it was fitted), and with the diagnosis's selection. The logged energy
is a measurement the fit never saw, so a candidate that closes a failed closure is supported by
physics outside the climate fit, and one that leaves it open is not.

It reads the diagnosis and replays; it does not change what the engine decides (the engine's
verdict is the default replay's closure). Units: relative error of the window's summed daily
energy, (replayed − logged) / logged, per input.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit.data.contract import Context
from glaudit.gap.energy import TOLERANCE, replay_closure
from glaudit.gap.fitting import fingerprint
from glaudit.gap.record import Diagnosis
from glaudit.gap.window import CLOSURE_LIMIT

#: Replays per window: the default, the selection and every candidate off its default.
DEFAULT, SELECTED = "default", "selected"


def closure_rows(ctx: Context, values: dict) -> dict:
    """``input -> relative error`` of the replay of ``ctx`` with effects at ``values``
    (effect units); empty when the window logs no daily energy or the replay fails
    (:func:`glaudit.gap.energy.replay_closure`, the energy gate's own measure)."""
    return replay_closure(ctx, fingerprint(ctx), values)


def replays(diag: Diagnosis) -> list[tuple[str, str, dict]]:
    """``(replay, effect, values)`` to close: the default replay, the selection (when there is
    one) and each candidate at its fitted magnitude, alone (candidates left at their default
    replay the default and are skipped)."""
    out = [(DEFAULT, "", {})]
    if diag.selected_values:
        out.append((SELECTED, ";".join(diag.selected_values), dict(diag.selected_values)))
    for c in diag.candidates:
        if c.magnitude is None or np.isclose(c.magnitude, c.default):
            continue
        out.append((f"candidate {c.rank}", c.effect, {c.effect: c.magnitude}))
    return out


def window_closure(ctx: Context, diag: Diagnosis) -> pd.DataFrame:
    """One row per replay of :func:`replays` and logged energy input: its relative error, and
    whether it closes (``|error| <= CLOSURE_LIMIT``) and closes better than the default.

    Columns: replay, effect, rank, magnitude, input, relative_error, closure_ok,
    default_error, closer (|error| smaller than the default's by more than the round-off
    slack :data:`glaudit.gap.energy.TOLERANCE`, so that a candidate that leaves the closure as
    the default does is not called closer on one machine and not on another)."""
    ranks = {c.effect: c.rank for c in diag.candidates}
    rows = []
    default = None
    for name, effect, values in replays(diag):
        errs = closure_rows(ctx, values)
        if default is None:
            default = errs
        for inp, rel in errs.items():
            rows.append({"replay": name, "effect": effect,
                         "rank": ranks.get(effect) if name.startswith("candidate") else None,
                         "magnitude": values.get(effect) if len(values) == 1 else None,
                         "input": inp, "relative_error": rel,
                         "closure_ok": bool(abs(rel) <= CLOSURE_LIMIT),
                         "default_error": default.get(inp),
                         "closer": bool(abs(rel) < abs(default.get(inp, np.inf))
                                        - TOLERANCE)})
    return pd.DataFrame(rows, columns=["replay", "effect", "rank", "magnitude", "input",
                                       "relative_error", "closure_ok", "default_error",
                                       "closer"])


def closing_effects(table: pd.DataFrame) -> list[str]:
    """The candidates whose replay closes every logged input that the default replay leaves
    open (``[]`` when the default closes, or no candidate closes all of them)."""
    if table.empty:
        return []
    d = table[table.replay == DEFAULT].set_index("input")["closure_ok"]
    failing = list(d[~d].index)
    if not failing:
        return []
    cand = table[table.replay.str.startswith("candidate") & table.input.isin(failing)]
    ok = cand.groupby("effect")["closure_ok"].agg(lambda s: bool(s.all()) and
                                                  len(s) == len(failing))
    return sorted(ok[ok].index, key=lambda e: int(cand[cand.effect == e]["rank"].iloc[0]))
