"""How much of the real-log gap a calibration can remove (``gap:calibration_explained``).

``06_calibration`` finds no candidate of the preprint's 24-candidate random search that passes
the gate. Is that the search, the twelve parameters, or an effect outside them? This module
puts beside the random search, on the same contexts, halves and gate
(:func:`glaudit.gates.gate_from`):

* a real bounded optimiser over the same twelve parameters and bounds:
  :func:`de_search`, ``scipy.optimize.differential_evolution`` minimising the mean
  scoring-half J with the same 1 °C guard as a penalty (the random search applies it when it
  selects), in the unit cube of the bounds (log-scaled where the search is), hGh kept above
  hAir as the search does (:func:`glaudit.calibrate.feasible`);
* the *effect-informed* simulator: named effects (:mod:`glaudit.gap.effects`) fitted jointly
  on the scoring halves (:func:`glaudit.gap.studies.season.joint_fit`), one shared magnitude per
  effect over all contexts, like the shared candidate.

Every variant is then judged on the validation halves it was not fitted on.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import differential_evolution
from tqdm.auto import tqdm

from glaudit import calibrate as K
from glaudit import gates, ranges, runcache
from glaudit.data.contract import Context
from glaudit.executor import parallel_map
from glaudit.gap import effects as E
from glaudit.provenance import code_fingerprint

GUARD_PENALTY = 10.0  # added to the mean scoring J of a vector that breaks the guard


def evaluate(contexts: list[Context], overrides: dict | None = None,
             effects: dict | None = None) -> pd.DataFrame:
    """:func:`glaudit.calibrate.evaluate` of a parameter vector with named effects on top."""
    return K.evaluate(contexts, overrides, E.scenario(effects or {}))


# ----------------------------------------------------------------- differential evolution
ORDER = tuple(K.BOUNDS)  # parameter indices in the optimiser's coordinate order


def from_unit(z) -> dict:
    """A point of the unit cube as parameter overrides (index → value) inside the bounds."""
    out = {}
    for i, u in zip(ORDER, np.clip(np.asarray(z, float), 0.0, 1.0)):
        out[i] = ranges.from_unit(u, *K.BOUNDS[i], i in K.LOG_SCALED)
    return K.feasible(out)


def to_unit(values: dict) -> np.ndarray:
    z = []
    for i in ORDER:
        lo, hi = K.BOUNDS[i]
        z.append(ranges.to_unit(float(np.clip(values[i], lo, hi)), lo, hi, i in K.LOG_SCALED))
    return np.asarray(z)


@dataclass(frozen=True)
class DESpec:
    """``scipy.optimize.differential_evolution`` settings (population = popsize × 12)."""

    popsize: int = 5
    maxiter: int = 8
    seed: int = 41
    mutation: tuple = (0.5, 1.0)
    recombination: float = 0.7
    init: str = "latinhypercube"


def penalised_j(frame: pd.DataFrame, default: pd.DataFrame) -> float:
    """Mean scoring-half J, plus :data:`GUARD_PENALTY` when the guard fails on any context
    (a failed replay fails it)."""
    guard = K.guard(default, frame)
    j = float(frame["scoring_J"].mean()) if frame["ok"].all() else np.inf
    return j + (0.0 if guard.all() else GUARD_PENALTY) if np.isfinite(j) else 1e3


def _chunk(task):
    zs, contexts, default = task
    return [penalised_j(evaluate(contexts, from_unit(z)), default) for z in zs]


def de_config(ids: list[str], spec: DESpec) -> dict:
    """What a differential-evolution result depends on (names its run-cache entry)."""
    return {"contexts": list(ids), "spec": asdict(spec), "code": code_fingerprint(__name__)}


def de_search(contexts: list[Context], spec: DESpec = DESpec(), *, n_jobs: int = 2,
              cache: Path | None = None, progress: bool = True) -> dict:
    """Differential evolution over the twelve parameters (see module doc), cached as the
    run-cache entry ``calibration_de/<hash>.json`` by the contexts, the spec and the code. Returns
    the best vector (``values``, index → value), its penalised scoring J, the evaluation count
    and the best value per generation."""
    ids = [c.id for c in contexts]
    config = de_config(ids, spec)
    out = runcache.load("calibration_de", config, cache)
    if out is not None:
        out["values"] = {int(k): v for k, v in out["values"].items()}
        return out
    default = K.evaluate(contexts)
    bar = tqdm(total=spec.maxiter, desc="differential evolution", disable=not progress)
    history = []

    def workers(func, zs):  # a map over the population, in n_jobs chunks (one task each)
        zs = list(zs)
        k = max(1, min(n_jobs, len(zs)))
        parts = [zs[i::k] for i in range(k)]
        res = parallel_map(_chunk, [((p, contexts, default),) for p in parts], n_jobs=k,
                           progress=False)
        out = np.empty(len(zs))
        for i in range(k):
            out[i::k] = res[i]
        return out

    def callback(intermediate_result):
        history.append(float(intermediate_result.fun))
        bar.update(1)

    r = differential_evolution(lambda z: _chunk(([z], contexts, default))[0],
                               [(0.0, 1.0)] * len(ORDER), popsize=spec.popsize,
                               maxiter=spec.maxiter, seed=spec.seed, mutation=spec.mutation,
                               recombination=spec.recombination, init=spec.init, polish=False,
                               updating="deferred", workers=workers, tol=0.0,
                               callback=callback)
    bar.close()
    out = {"values": from_unit(r.x), "penalised_scoring_J": float(r.fun), "nfev": int(r.nfev),
           "generations": int(r.nit), "history": history, "contexts": ids, "spec": asdict(spec)}
    runcache.save("calibration_de", config, out, cache)
    return out


# ----------------------------------------------------------------- the comparison table
def variant_row(name: str, how: str, default: pd.DataFrame, frame: pd.DataFrame) -> dict:
    """One simulator variant judged on the validation halves, with the preprint's gate."""
    g = gates.gate_from(default, frame)
    d = default.set_index("context")
    c = frame.set_index("context").reindex(d.index)
    worst_t = float((c["validation_rmse_t"] - d["validation_rmse_t"]).max())
    return {"variant": name, "how": how, "windows": g.windows, "improved": g.improved,
            "mean_validation_J": float(c["validation_J"].mean()),
            "mean_delta_J": g.mean_delta_j,
            "mean_delta_T_rmse": float((d["validation_rmse_t"] - c["validation_rmse_t"]).mean()),
            "worst_T_rmse_increase": worst_t,
            "mean_scoring_J": float(c["scoring_J"].mean()),
            "guard": "holds" if g.guard_passed else "fails",
            "gate": "passes" if g.passed else "fails", "gate_reason": g.reason}


def guard_breakdown(contexts: list[Context], default: pd.DataFrame, effect_values: dict
                    ) -> pd.DataFrame:
    """Why the effect-informed simulator passes or fails the gate: every selected effect
    alone at its jointly fitted magnitude, then all together, judged on the validation halves
    against default GreenLight. Per row: contexts improved, mean ΔJ, the worst temperature-RMSE
    increase (°C) and its context, and every context that breaks the 1 °C guard."""
    d = default.set_index("context")
    rows = []
    parts = [({k: v}, k) for k, v in effect_values.items()]
    if len(effect_values) > 1:
        parts.append((dict(effect_values), "all together"))
    for values, label in parts:
        c = evaluate(contexts, None, values).set_index("context").reindex(d.index)
        worse = c["validation_rmse_t"] - d["validation_rmse_t"]
        broken = ~K.guard(default, c.reset_index()).to_numpy()
        rows.append({"effects": label,
                     "magnitudes": "; ".join(f"{k} = {v:.4g} {E.get(k).units}"
                                             for k, v in values.items()),
                     "contexts": len(d),
                     "improved": int((d["validation_J"] - c["validation_J"] > 0).sum()),
                     "mean_delta_J": float((d["validation_J"] - c["validation_J"]).mean()),
                     "worst_T_rmse_increase": float(worse.max()),
                     "worst_context": str(worse.idxmax()),
                     "guard_breaking_contexts": "; ".join(d.index[broken]) or "-"})
    return pd.DataFrame(rows)

