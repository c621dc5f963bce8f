"""Simulator-side audit checks: learnability against the rule floor, CO2 timing, ablation
indices, and the actuation-proxy sweep. Plain functions over run results and traces.
"""
from __future__ import annotations

from dataclasses import replace
from itertools import combinations

import numpy as np
import pandas as pd

from glaudit import components as C
from glaudit import physics
from glaudit.sim import CONFIGS
from glaudit.train import (PPOSettings, RunSpec, evaluate_rule_floor, load_curve,
                           summarize_trace)

RADIATION_BINS = physics.RADIATION_BINS
BIN_LABELS = ("0-50", "50-100", "100-200", "200+")


def base_spec(p: dict, config: str = "component_tomato", seed: int = 42,
              total_steps: int | None = None, weights: tuple = (), params: tuple = ()) -> RunSpec:
    """A run spec from a notebook's profile parameters."""
    return RunSpec(config=config, seed=seed, total_steps=int(total_steps or p["total_steps"]),
                   start_days=tuple(p["start_days"]), growth_year=int(p["growth_year"]),
                   season_days=int(p["season_days"]), weights=tuple(weights),
                   params=tuple(sorted((int(k), float(v)) for k, v in dict(params).items())),
                   ppo=PPOSettings(n_steps=int(p["n_steps"]), batch_size=int(p["batch_size"]),
                                   n_epochs=int(p["n_epochs"])),
                   checkpoint_every=int(p.get("checkpoint_every", 50_000)))


def results_frame(results: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(results)


def rule_floor(spec: RunSpec) -> dict:
    """Native return of the rule controller in the spec's envs (per start day and mean)."""
    return summarize_trace(evaluate_rule_floor(spec))


def learning_curves(specs: dict[str, list[RunSpec]], cache, bin_steps: int = 50_000
                    ) -> pd.DataFrame:
    """Learning curves for ``figS1``: native return per training season of *complete* training
    episodes, per configuration, training start day and bin of ``bin_steps`` timesteps (``bin``
    is the bin's upper edge, ``timesteps`` the mean step count of its episodes, the x to plot),
    averaged per seed first and then over seeds (``mean``, ``sd``, ``n_seeds``). Start days
    are kept apart because their weather, and so their returns, differ by ~1000 per season."""
    rows = []
    for config, group in specs.items():
        for spec in group:
            c = load_curve(spec, cache)
            c = c[c["complete"]]
            rows.append(c.assign(config=config, seed=spec.seed,
                                 bin=-(-c["timesteps"] // bin_steps) * bin_steps))
    cols = ["config", "start_day", "bin", "timesteps", "mean", "sd", "n_seeds"]
    if not rows or not sum(len(r) for r in rows):
        return pd.DataFrame(columns=cols)
    per_seed = (pd.concat(rows).groupby(["config", "start_day", "bin", "seed"])
                .agg(native_return=("native_return", "mean"), timesteps=("timesteps", "mean"))
                .reset_index())
    out = per_seed.groupby(["config", "start_day", "bin"]).agg(
        timesteps=("timesteps", "mean"), mean=("native_return", "mean"),
        sd=("native_return", "std"), n_seeds=("native_return", "count")).reset_index()
    return out[cols]


def learnability_table(res: pd.DataFrame, floor_return: float) -> pd.DataFrame:
    """``tab:500k``: mean ± sd over seeds, matched-seed margin vs scalar, PASS/FAIL vs floor.

    PASS means every seed's native return exceeds the rule floor's.
    """
    scalar = res[res.config == "scalar_tomato"].set_index("seed")["native_return"]
    rows = []
    for cfg in CONFIGS:
        r = res[res.config == cfg].set_index("seed")["native_return"]
        if r.empty:
            continue
        margin = (r - scalar.reindex(r.index)).dropna()
        rows.append({"config": CONFIGS[cfg].label, "n_seeds": len(r), "mean": r.mean(),
                     "sd": r.std(ddof=1) if len(r) > 1 else np.nan,
                     "margin_vs_scalar": np.nan if cfg == "scalar_tomato" else margin.mean(),
                     "margin_sd": np.nan if cfg == "scalar_tomato" or len(margin) < 2
                     else margin.std(ddof=1),
                     "rule_floor": floor_return, "min_seed": r.min(),
                     "status": "PASS" if (r > floor_return).all() else "FAIL"})
    return pd.DataFrame(rows)


def matched_seed_table(res: pd.DataFrame, floor_return: float,
                       configs: tuple[str, str] = ("scalar_tomato", "component_tomato")
                       ) -> pd.DataFrame:
    """``S9``-style table: one row per seed present in both configurations (native return of
    each, component − scalar, each one's margin over the rule floor, both above it?) and a
    ``mean`` row. Native returns are per season, as in ``learnability_table``."""
    a, b = (res[res.config == c].set_index("seed")["native_return"] for c in configs)
    seeds = sorted(set(a.index) & set(b.index))
    t = pd.DataFrame({"seed": [str(s) for s in seeds], "scalar": a[seeds].to_numpy(),
                      "component": b[seeds].to_numpy()})
    t["component_minus_scalar"] = t["component"] - t["scalar"]
    t["scalar_vs_floor"] = t["scalar"] - floor_return
    t["component_vs_floor"] = t["component"] - floor_return
    t["both_clear_floor"] = (t["scalar_vs_floor"] > 0) & (t["component_vs_floor"] > 0)
    mean = t.drop(columns=["seed", "both_clear_floor"]).mean().to_dict()
    mean.update(seed="mean", both_clear_floor=bool(t["both_clear_floor"].all()))
    return pd.concat([t, pd.DataFrame([mean])], ignore_index=True)


def co2_timing(trace: pd.DataFrame) -> dict:
    """Day/night CO2 action contrast and mean action per radiation bin (normalised u_CO2)."""
    day = trace["radiation"] > C.DAY_RADIATION
    bins = pd.cut(trace["radiation"], RADIATION_BINS, labels=BIN_LABELS, right=False)
    by_bin = trace.groupby(bins, observed=False)["co2"].mean()
    return {"day_mean": trace.loc[day, "co2"].mean(), "night_mean": trace.loc[~day, "co2"].mean(),
            "contrast": trace.loc[day, "co2"].mean() - trace.loc[~day, "co2"].mean(),
            "n_day": int(day.sum()), "n_night": int((~day).sum()),
            **{f"bin_{k}": by_bin.get(k, np.nan) for k in BIN_LABELS}}


def co2_table(traces: dict[tuple[str, int], pd.DataFrame]) -> pd.DataFrame:
    """``S12``: per replay (training seed) the component and scalar CO2 timing and margins."""
    rows = []
    for (cfg, seed), tr in traces.items():
        rows.append({"replay_seed": seed, "config": cfg, **co2_timing(tr)})
    df = pd.DataFrame(rows)
    out = []
    for seed, g in df.groupby("replay_seed"):
        comp = g[g.config == "component_tomato"].iloc[0]
        scal = g[g.config == "scalar_tomato"].iloc[0]
        row = {"replay_seed": seed, "contrast_component": comp.contrast,
               "contrast_scalar": scal.contrast, "contrast_margin": comp.contrast - scal.contrast,
               "n_day": comp.n_day, "n_night": comp.n_night}
        for k in BIN_LABELS:
            row[f"margin_{k}"] = comp[f"bin_{k}"] - scal[f"bin_{k}"]
        out.append(row)
    return pd.DataFrame(out)


ABLATIONS = {  # S1 rows: name -> components removed (weight 0)
    "Full component-reward tomato": (),
    "No gated CO2 term": ("co2_direction",),
    "No actuation proxy": ("actuation_proxy",),
    "No humidity term": ("humidity_vpd",),
    "No screen term": ("screen",),
}


def removed(names) -> tuple:
    return tuple((n, 0.0) for n in sorted(names))


def ablation_specs(p: dict, seeds, pairs_of=None) -> dict[str, list[RunSpec]]:
    """Every run the ablation notebook needs, keyed by what it removes."""
    specs: dict[str, list[RunSpec]] = {"scalar": [base_spec(p, "scalar_tomato", s) for s in seeds],
                                       "full": [base_spec(p, "component_tomato", s) for s in seeds]}
    for k in C.NAMES:
        specs[k] = [base_spec(p, "component_tomato", s, weights=removed([k])) for s in seeds]
    for j, k in combinations(pairs_of or C.NAMES, 2):
        specs[f"{j}+{k}"] = [base_spec(p, "component_tomato", s, weights=removed([j, k]))
                             for s in seeds]
    return specs


def ablation_tables(returns: dict[str, pd.Series]) -> tuple[pd.DataFrame, pd.DataFrame,
                                                              pd.DataFrame]:
    """``S1`` (ablation), ``S2`` (one-out ranking), ``S3`` (top pairwise interactions).

    ``returns[key]`` is the native return per seed. With R_full, R_-k, R_-jk the mean native
    returns over seeds of the full component reward, without k, and without j and k, and
    R_scalar that of the scalar baseline:

    * one-out index of k: (R_full − R_-k) / R_scalar  (positive: removing k lowers reward);
    * pairwise interaction of j, k: (R_-j + R_-k − R_-jk − R_full) / R_scalar, i.e. how much
      more the pair contributes together than the sum of their one-out contributions.

    Runs of the same seed share their start states and PPO seed, so each index is also the mean
    of per-seed indices; ``se`` is their standard error (sd over seeds / √n, same units), the
    seed-to-seed noise an index must exceed to rank anything.
    """
    mean = {k: v.mean() for k, v in returns.items()}

    def se(numerator: pd.Series) -> float:
        n = numerator.notna().sum()
        return float(numerator.std(ddof=1) / np.sqrt(n) / abs(mean["scalar"])) if n > 1 \
            else np.nan
    r_full, r_scalar = mean["full"], mean["scalar"]
    s1 = [{"configuration": "Scalar-reward tomato baseline", "native_mean": r_scalar,
           "native_sd": returns["scalar"].std(ddof=1), "delta_vs_full": r_scalar - r_full,
           "delta_vs_scalar": 0.0}]
    for label, comps in ABLATIONS.items():
        key = "full" if not comps else comps[0]
        s1.append({"configuration": label, "native_mean": mean[key],
                   "native_sd": returns[key].std(ddof=1), "delta_vs_full": mean[key] - r_full,
                   "delta_vs_scalar": mean[key] - r_scalar})
    full = returns["full"]
    s2 = pd.DataFrame([{"component": C.COMPONENTS[k].title,
                        "one_out_index": (r_full - mean[k]) / abs(r_scalar),
                        "se": se(full - returns[k])}
                       for k in C.NAMES if k in mean]).sort_values("one_out_index",
                                                                   ascending=False)
    pairs = []
    for key in mean:
        if "+" in key:
            j, k = key.split("+")
            pairs.append({"pair": f"{C.COMPONENTS[j].title} x {C.COMPONENTS[k].title}",
                          "interaction_index": (mean[j] + mean[k] - mean[key] - r_full)
                          / abs(r_scalar),
                          "se": se(returns[j] + returns[k] - returns[key] - full)})
    s3 = pd.DataFrame(pairs, columns=["pair", "interaction_index", "se"]).sort_values(
        "interaction_index", ascending=False)
    return pd.DataFrame(s1), s2.reset_index(drop=True), s3.reset_index(drop=True)


def sweep_row(label: str, weight, traces: list[pd.DataFrame], season_days: int) -> dict:
    """``S4`` row: native reward per step (mean/sd over seeds) and actuation proxy per day."""
    rew = [t["native_reward"].mean() for t in traces]
    prox = [t.groupby("start_day")["actuation_proxy"].sum().mean() / season_days for t in traces]
    return {"configuration": label, "proxy_weight": weight, "reward_mean": np.mean(rew),
            "reward_sd": np.std(rew, ddof=1) if len(rew) > 1 else np.nan,
            "proxy_mean": np.mean(prox), "proxy_sd": np.std(prox, ddof=1) if len(prox) > 1
            else np.nan}


def with_weight(spec: RunSpec, component: str, weight: float) -> RunSpec:
    w = dict(spec.weights)
    w[component] = float(weight)
    return replace(spec, weights=tuple(sorted((k, v) for k, v in w.items() if v != 1.0)))
