"""The preprint's calibration gate, defined once: a simulator candidate may be used as evidence
only when (1) its validation J improves on most calibration windows (strictly more than half)
and (2) the guard holds: no window's validation temperature RMSE worsens by more than 1 °C
against the default parameters. The temperature guard alone is *not* the gate.

Counts are of *windows* (a team's days), not of contexts: a window's contexts differ only by
the missing-data policy, which gives identical replays wherever nothing is missing, so
counting contexts would count such a window twice. A window's change is the mean over its
policies, its temperature worsening the largest."""
from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from glaudit import calibrate
from glaudit.data.contract import POLICIES

GUARD_C = calibrate.GUARD_T  # °C, the largest allowed per-context worsening of validation T RMSE


@dataclass(frozen=True)
class GateResult:
    passed: bool
    improved: int      # windows with lower validation J than default
    windows: int
    guard_passed: bool
    mean_delta_j: float  # mean over windows

    @property
    def reason(self) -> str:
        parts = [f"validation J improves on {self.improved}/{self.windows} windows"
                 f" ({'most' if self.improved * 2 > self.windows else 'not most'})",
                 f"temperature guard {'holds' if self.guard_passed else 'fails'}",
                 f"mean validation delta J {self.mean_delta_j:+.3f}"]
        return ("passes the gate: " if self.passed else "fails the gate: ") + "; ".join(parts)


def window_of(context_id: str) -> str:
    """The calibration window of a context: its id without the missing-data policy."""
    head, _, last = str(context_id).rpartition("/")
    return head if head and last in POLICIES else str(context_id)


def window_changes(rows: "pd.DataFrame") -> "pd.DataFrame":
    """Per window (index) from per-context rows (``context``, ``delta_J``: default minus
    candidate validation J; ``worse_T``: candidate minus default validation temperature RMSE,
    °C): ``delta_J`` the mean over the window's policies, ``worse_T`` the largest; a failed
    replay (NaN) makes both NaN. The one definition of a window's change, used by the gate and
    by the claims read from its table."""
    w = rows.assign(window=[window_of(i) for i in rows["context"]])
    g = w.groupby("window", sort=True)
    return pd.DataFrame({"delta_J": g["delta_J"].apply(lambda s: s.mean(skipna=False)),
                         "worse_T": g["worse_T"].apply(lambda s: s.max(skipna=False))})


def per_window(default: "pd.DataFrame", candidate: "pd.DataFrame") -> "pd.DataFrame":
    """:func:`window_changes` of two :func:`glaudit.calibrate.evaluate` frames (default and
    candidate on the same contexts)."""
    d = default.set_index("context")
    c = candidate.set_index("context").reindex(d.index)
    return window_changes(pd.DataFrame({
        "context": d.index, "delta_J": (d["validation_J"] - c["validation_J"]).to_numpy(),
        "worse_T": (c["validation_rmse_t"] - d["validation_rmse_t"]).to_numpy()}))


def gate_from(default: "pd.DataFrame", candidate: "pd.DataFrame") -> GateResult:
    """The gate for any simulator variant, from two :func:`glaudit.calibrate.evaluate` frames
    (columns ``context``, ``validation_J``, ``validation_rmse_t``) of default GreenLight and of
    the variant on the same contexts, counted over windows (:func:`per_window`); a failed
    replay counts as no improvement and as a guard failure."""
    w = per_window(default, candidate)
    improved = int((w["delta_J"] > 0).sum())
    guard = bool((w["worse_T"] <= GUARD_C).all())
    return GateResult(passed=improved * 2 > len(w) and guard, improved=improved,
                      windows=len(w), guard_passed=guard,
                      mean_delta_j=float(w["delta_J"].mean()))


def preprint_gate(res: calibrate.SearchResult) -> GateResult:
    """The gate for the selected candidate of a calibration search."""
    return gate_from(res.default, res.evaluations[res.evaluations.candidate == res.selected])


def search_summary(res: calibrate.SearchResult) -> "pd.DataFrame":
    """``ext:calibration_search_summary``: :func:`glaudit.calibrate.gate_summary` with its
    guard-only row named for what it is, and the preprint's gate as its own row."""
    s = calibrate.gate_summary(res).copy()
    s["criterion"] = s["criterion"].replace(
        {"selected candidate passes the gate":
         "selected candidate passes the 1 °C temperature guard on every context"})
    g = preprint_gate(res)
    counted = s["criterion"] == "contexts with lower validation J"
    s.loc[counted, "value"] = f"{g.improved}/{g.windows}"
    s.loc[counted, "criterion"] = "windows with lower validation J"
    return pd.concat([s, pd.DataFrame([{"criterion": "selected candidate passes the preprint's "
                                        "gate (J improves on most windows and the guard holds)",
                                        "value": g.passed}])], ignore_index=True)
