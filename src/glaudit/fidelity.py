"""Rule fidelity: how well a shallow decision tree reproduces each learned actuator channel
(preprint ``tab:rule_fidelity``, ``fig:rule_fidelity_delta``, Tables S5, S10 and S11).

For one evaluation trace (:func:`glaudit.train.rollout`, one row per 15-min step):

* **target** — the final normalised control of a channel at the step (rule + residual, in
  [0, 1]), for the six GreenLight actuators of :data:`ACTUATORS`;
* **features** — what a grower's rule could read at decision time (:data:`FEATURES`): the
  indoor state *before* the step (the previous row's post-step state), the outside weather
  driving the step, and the hour of day as sine and cosine. ``par_total`` is the PAR reaching
  the crop from sun and lamps, approximated from outside radiation and the previous step's lamp
  control with GreenLight's default coefficients (:func:`par_total`); the first step of each
  season, which has no previous state, is dropped;
* **held-out blocks** — each season is cut into :data:`N_BLOCKS` contiguous time blocks, and
  every tree is scored on out-of-block predictions (``GroupKFold`` over the blocks of all
  seasons), so neighbouring 15-min steps never sit on both sides of a split;
* **scores** — R² and MAE of the out-of-block predictions, the top feature (largest impurity
  importance of the tree fitted on all rows) and the target's variance. A channel whose
  variance is below :data:`MIN_VARIANCE` is marked ``near_constant``: its R² says nothing.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd

from glaudit import components as C
from glaudit import greenlight as GL
from glaudit.errors import DataError
from glaudit.executor import parallel_map
from glaudit.greenlight import default_parameters

#: Trace control column -> the preprint's actuator name.
ACTUATORS = {"boil": "uBoil", "co2": "uCO2", "thscr": "uThScr", "vent": "uVent",
             "lamp": "uLamp", "blscr": "uBlScr"}
#: Feature -> (unit, the preprint's name for it).
FEATURES = {
    "rh_air": ("%", "RHair"), "par_total": ("umol m-2 s-1", "PAR total"),
    "vpd": ("kPa", "VPD"), "hour_sin": ("-", "hour sine"), "hour_cos": ("-", "hour cosine"),
    "rh_out": ("%", "outside RH"), "wind": ("m s-1", "wind speed"),
    "radiation": ("W m-2", "radiation"), "t_air": ("°C", "air temperature"),
    "co2_air": ("ppm", "CO2"), "t_out": ("°C", "outside temperature"),
}
DEPTH = 4
N_BLOCKS = 5
MIN_VARIANCE = 1e-4  # (normalised control)^2: below it a channel barely moves
FOREST = {"n_estimators": 50, "min_samples_leaf": 5, "max_features": 0.5}


def _greenlight_defaults() -> dict[str, float]:
    p = default_parameters()
    return {name: p[GL.BY_NAME[name]] for name in
            ("etaGlobPar", "parJtoUmolSun", "thetaLampMax", "etaLampPar", "zetaLampPar")}


def par_total(radiation, lamp):
    """PAR from sun and lamps in µmol m-2 s-1: radiation (W m-2) × etaGlobPar × parJtoUmolSun
    (outside the cover) + lamp control × thetaLampMax × etaLampPar × zetaLampPar, with
    GreenLight's default coefficients (116 W m-2 lamps give about 187 µmol m-2 s-1)."""
    g = _greenlight_defaults()
    sun = np.asarray(radiation, float) * g["etaGlobPar"] * g["parJtoUmolSun"]
    lamps = np.asarray(lamp, float) * g["thetaLampMax"] * g["etaLampPar"] * g["zetaLampPar"]
    return sun + lamps


def design(trace: pd.DataFrame) -> pd.DataFrame:
    """Decision-time features, the six targets and the held-out block of every step.

    Needs the columns of :func:`glaudit.train.rollout` (``start_day``, ``step``, ``hour``,
    states, weather incl. ``rh_out`` and ``wind``, and the six controls).
    """
    need = ["start_day", "step", "hour", "t_air", "rh_air", "co2_air", "radiation", "t_out",
            "rh_out", "wind", *ACTUATORS]
    missing = [c for c in need if c not in trace.columns]
    if missing:
        raise DataError(None, f"trace lacks column(s) {missing} (re-make it with the current "
                              "glaudit.train.rollout)")
    rows = []
    for _, ep in trace.sort_values(["start_day", "step"]).groupby("start_day", sort=True):
        prev = ep.shift(1)  # the state the policy saw when it chose this step's control
        hour_before = (ep["hour"] - 0.25) % 24.0
        d = pd.DataFrame({
            "start_day": ep["start_day"], "step": ep["step"],
            "t_air": prev["t_air"], "rh_air": prev["rh_air"], "co2_air": prev["co2_air"],
            "vpd": C.vpd_kpa(prev["t_air"], prev["rh_air"]),
            "par_total": par_total(ep["radiation"], prev["lamp"]),
            "hour_sin": np.sin(2 * np.pi * hour_before / 24.0),
            "hour_cos": np.cos(2 * np.pi * hour_before / 24.0),
            "rh_out": ep["rh_out"], "wind": ep["wind"], "radiation": ep["radiation"],
            "t_out": ep["t_out"]})
        for c in ACTUATORS:
            d[c] = ep[c]
        n = len(ep)
        d["block"] = np.minimum((np.arange(n) * N_BLOCKS) // max(n, 1), N_BLOCKS - 1)
        rows.append(d.iloc[1:])
    out = pd.concat(rows, ignore_index=True)
    out["group"] = out["start_day"].astype(str) + "/" + out["block"].astype(str)
    return out


@dataclass(frozen=True)
class ChannelFit:
    channel: str
    r2: float
    mae: float
    top_feature: str
    variance: float
    rows: int

    @property
    def near_constant(self) -> bool:
        return self.variance < MIN_VARIANCE


def _model(kind: str, depth: int | None, min_leaf: int, seed: int):
    from sklearn.ensemble import RandomForestRegressor
    from sklearn.tree import DecisionTreeRegressor

    if kind == "tree":
        return DecisionTreeRegressor(max_depth=depth, min_samples_leaf=min_leaf,
                                     random_state=seed)
    if kind == "forest":
        return RandomForestRegressor(max_depth=depth, random_state=seed, n_jobs=1, **FOREST)
    raise ValueError(f"unknown surrogate {kind!r}; 'tree' or 'forest'")


def fit_channel(d: pd.DataFrame, channel: str, *, kind: str = "tree", depth: int | None = DEPTH,
                min_leaf: int = 1, seed: int = 0) -> ChannelFit:
    """Out-of-block R² and MAE of a surrogate for one channel, its top feature and variance."""
    from sklearn.metrics import mean_absolute_error, r2_score
    from sklearn.model_selection import GroupKFold, cross_val_predict

    X = d[list(FEATURES)].to_numpy(float)
    y = d[channel].to_numpy(float)
    finite = np.isfinite(X).all(axis=1) & np.isfinite(y)
    X, y, groups = X[finite], y[finite], d["group"].to_numpy()[finite]
    var = float(np.var(y))
    n_groups = len(np.unique(groups))
    if n_groups < 2:
        raise DataError(None, f"{channel}: {n_groups} time block(s); held-out R² needs >= 2")
    cv = GroupKFold(n_splits=min(N_BLOCKS, n_groups))
    pred = cross_val_predict(_model(kind, depth, min_leaf, seed), X, y, groups=groups, cv=cv)
    r2 = float(r2_score(y, pred)) if var > 0 else float("nan")
    full = _model(kind, depth, min_leaf, seed).fit(X, y)
    imp = np.asarray(full.feature_importances_)
    top = list(FEATURES)[int(np.argmax(imp))] if imp.sum() > 0 else ""
    return ChannelFit(channel, r2, float(mean_absolute_error(y, pred)), top, var, int(len(y)))


def fidelity(traces: dict[tuple, pd.DataFrame], *, kind: str = "tree", depth: int | None = DEPTH,
             min_leaf: int = 1, seed: int = 0) -> pd.DataFrame:
    """One row per (run key..., channel) over ``traces`` keyed by tuples such as
    (configuration, seed): r2, mae, top_feature, variance, near_constant, rows."""
    rows = []
    for key, trace in traces.items():
        d = design(trace)
        for ch in ACTUATORS:
            f = fit_channel(d, ch, kind=kind, depth=depth, min_leaf=min_leaf, seed=seed)
            rows.append({"key": key, "channel": ch, "actuator": ACTUATORS[ch], "r2": f.r2,
                         "mae": f.mae, "top_feature": f.top_feature, "variance": f.variance,
                         "near_constant": f.near_constant, "rows": f.rows})
    return pd.DataFrame(rows)


def fit_runs(traces: dict[tuple[str, int], pd.DataFrame], *, n_jobs: int | None = None,
             seed: int = 0, **kw) -> pd.DataFrame:
    """:func:`fidelity` of every (configuration, seed) trace, one task per trace through the
    shared executor (seeded, so deterministic); ``config`` and ``seed`` columns in place of
    the key."""
    out = parallel_map(partial(fidelity, seed=seed, **kw), [({k: t},) for k, t in traces.items()],
                       n_jobs=n_jobs, desc="rule fidelity")
    df = pd.concat(out, ignore_index=True)
    df["config"] = [k[0] for k in df["key"]]
    df["seed"] = [k[1] for k in df["key"]]
    return df.drop(columns="key")


def trace_health(trace: pd.DataFrame) -> dict:
    """Rows, finite rows (every state, weather and control finite), and non-finite rows."""
    cols = ["t_air", "rh_air", "co2_air", "radiation", "t_out", *ACTUATORS]
    finite = np.isfinite(trace[cols].to_numpy(float)).all(axis=1)
    return {"rows": int(len(trace)), "finite_rows": int(finite.sum()),
            "nonfinite_rows": int((~finite).sum())}


def failures(health: dict, planned_rows: dict, season_rows: dict, config: str) -> int:
    """Terminated seasons plus non-finite rows over the runs of ``config`` (S10's last row).

    ``health``, ``planned_rows`` and ``season_rows`` are keyed by run key ``(config, seed)``:
    :func:`trace_health` of the run's trace, the rows its evaluation should have recorded, and
    the rows of one season. A season cut short by a termination leaves
    (planned − recorded) // season rows missing."""
    return int(sum((planned_rows[k] - h["rows"]) // max(season_rows[k], 1) + h["nonfinite_rows"]
                   for k, h in health.items() if k[0] == config))


def summarise(fits: pd.DataFrame, configs: tuple[str, str] = ("component", "scalar")
              ) -> pd.DataFrame:
    """Per channel: mean R² (and seed sd) of each configuration, the most frequent top feature,
    the mean variance, and the seed-paired R² difference (first − second) with its standard
    error. ``fits`` needs columns ``config`` and ``seed`` (from its key)."""
    a, b = configs
    rows = []
    for ch in ACTUATORS:
        f = fits[fits["channel"] == ch]
        row = {"actuator": ACTUATORS[ch], "channel": ch}
        for cfg in configs:
            g = f[f["config"] == cfg]
            row[f"r2_{cfg}"] = float(g["r2"].mean())
            row[f"r2_{cfg}_sd"] = float(g["r2"].std(ddof=1)) if len(g) > 1 else float("nan")
            row[f"top_{cfg}"] = FEATURES[g["top_feature"].mode().iloc[0]][1] if len(g) else ""
            row[f"variance_{cfg}"] = float(g["variance"].mean())
            row[f"near_constant_{cfg}"] = bool(g["near_constant"].any())
        pa = f[f["config"] == a].set_index("seed")["r2"]
        pb = f[f["config"] == b].set_index("seed")["r2"]
        delta = (pa - pb).dropna()
        row["delta_r2"] = float(delta.mean()) if len(delta) else float("nan")
        row["delta_r2_se"] = (float(delta.std(ddof=1) / np.sqrt(len(delta)))
                              if len(delta) > 1 else float("nan"))
        row["n_seeds"] = int(len(delta))
        rows.append(row)
    return pd.DataFrame(rows)
