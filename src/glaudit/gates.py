"""The preprint's calibration gate, defined once: a simulator candidate may be used as evidence
only when (1) its validation J improves on most contexts (strictly more than half) and (2) the
guard holds: no context's validation temperature RMSE worsens by more than 1 °C against the
default parameters. The temperature guard alone is *not* the gate."""
from __future__ import annotations

from dataclasses import dataclass

from glaudit import calibrate

GUARD_C = calibrate.GUARD_T  # °C, the largest allowed per-context worsening of validation T RMSE


@dataclass(frozen=True)
class GateResult:
    passed: bool
    improved: int      # contexts with lower validation J than default
    contexts: int
    guard_passed: bool
    mean_delta_j: float

    @property
    def reason(self) -> str:
        parts = [f"validation J improves on {self.improved}/{self.contexts} contexts"
                 f" ({'most' if self.improved * 2 > self.contexts else 'not most'})",
                 f"temperature guard {'holds' if self.guard_passed else 'fails'}",
                 f"mean validation delta J {self.mean_delta_j:+.3f}"]
        return ("passes the gate: " if self.passed else "fails the gate: ") + "; ".join(parts)


def preprint_gate(res: calibrate.SearchResult) -> GateResult:
    """The gate for the selected candidate of a calibration search."""
    g = calibrate.gates_table(res).iloc[:-1]
    improved = int((g["delta_J"] > 0).sum())
    guard = bool((g["candidate_T_rmse"] - g["default_T_rmse"] <= GUARD_C).all())
    return GateResult(passed=improved * 2 > len(g) and guard, improved=improved, contexts=len(g),
                      guard_passed=guard, mean_delta_j=float(g["delta_J"].mean()))


def search_summary(res: calibrate.SearchResult) -> "pd.DataFrame":
    """``ext:calibration_search_summary``: :func:`glaudit.calibrate.gate_summary` with its
    guard-only row named for what it is, and the preprint's gate as its own row."""
    import pandas as pd

    s = calibrate.gate_summary(res).copy()
    s["criterion"] = s["criterion"].replace(
        {"selected candidate passes the gate":
         "selected candidate passes the 1 °C temperature guard on every context"})
    g = preprint_gate(res)
    return pd.concat([s, pd.DataFrame([{"criterion": "selected candidate passes the preprint's "
                                        "gate (J improves on most contexts and the guard holds)",
                                        "value": g.passed}])], ignore_index=True)
