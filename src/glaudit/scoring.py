"""AGC log scoring: the seven components' daily proxies per team, season scores, and their
team-level rank correlation with yields (preprint ``fig:real_log_bridge`` and Table S13).

The chain, one function each:

1. :func:`team_days` — one row per team and calendar day: the daily summary of its logs
   (:mod:`glaudit.data.daily`), or, for a team whose climate file is absent, the summary that
   its daily resource table and the shared weather still give (AGC2's five non-Reference teams).
2. :func:`season_scores` — per team, the season mean of each component's daily proxy over the
   days on which the proxy's inputs are logged (:data:`glaudit.components.DAILY_INPUTS`), and of
   the composites. Within a dataset a component is compared only on channels every team logs:
   a channel present for some teams only is dropped for all (see :func:`common_channels`), so a
   ranking never mixes a measured channel with a missing one.
3. :func:`correlations` — Spearman's rho of each score with the yield per dataset: exact
   two-sided permutation p over all n! orderings (n <= 8), asymptotic p, a seeded percentile
   bootstrap CI; the pooled correlation after within-dataset z-scoring with a 100,000-draw
   Monte Carlo permutation p; BH-FDR q over the whole family.

Composites: ``composite`` is the sum of the seven components (the preprint's conditional
prior). The preprint compares it with "an earlier physics-prior variant" that it does not
define; our comparator, :data:`UNCONDITIONAL`, is the sum of the three components that carry
no conditional action gate (temperature comfort, humidity/VPD band, actuation burden), i.e. the
conditional prior without its four gated action terms.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from glaudit import components as C
from glaudit import stats
from glaudit.data import readers
from glaudit.data.daily import UNITS, daily_summary, resources_summary
from glaudit.data.store import DataStore
from glaudit.data.teams import source_teams, team_data
from glaudit.errors import DataError

#: The comparator of the conditional composite (see the module docstring).
UNCONDITIONAL = ("temperature_comfort", "humidity_vpd", "actuation_proxy")
COMPOSITES = {"composite": C.NAMES, "unconditional": UNCONDITIONAL}
#: A team's season score needs at least this many days with the proxy's inputs logged.
MIN_DAYS = 7
#: A channel counts as logged by a team when it is finite on at least this share of its days.
MIN_CHANNEL_SHARE = 0.5
POOLED_RESAMPLES = 100_000
BOOTSTRAP_RESAMPLES = 9_999


@dataclass(frozen=True)
class Dataset:
    """One AGC edition as the log scoring reads it."""

    name: str
    source: str         # the team-data source of its climate logs (glaudit.data.teams)
    crop: str
    in_preprint: bool   # part of the preprint's AGC1/2/4 bridge (AGC3 is beyond it)
    resources_only: str = ""  # how teams without a climate file are summarised, if they are


DATASETS = {
    "agc1": Dataset("agc1", "agc1", "cucumber", True),
    "agc2": Dataset("agc2", "agc2", "cherry_tomato", True,
                    "daily Resources.csv (Heat_cons, ElecHigh + ElecLow, CO2_cons) and the "
                    "shared Weather.csv"),
    "agc3": Dataset("agc3", "agc3-exp1", "lettuce", False),
    "agc4": Dataset("agc4", "agc4", "tomato", True),
}


# ------------------------------------------------------------------ 1. team days
def resources_days(store: DataStore, ds: Dataset, team: str) -> pd.DataFrame:
    """Daily summary of a team that has a daily resource table but no climate file (AGC2):
    :func:`glaudit.data.daily.resources_summary` of its ``Resources.csv`` and the weather."""
    if ds.name != "agc2":
        raise DataError(None, f"{ds.name}/{team}: no climate file and no resource-only summary "
                              "for this dataset")
    return resources_summary(ds.source, team, readers.agc2_resources(store, team),
                             readers.agc2_weather(store))


def teams_with_yields(yields: pd.DataFrame, ds: Dataset) -> list[str]:
    return list(yields.loc[yields["dataset"] == ds.name, "team"])


def team_days(store: DataStore, ds: Dataset, teams: list[str] | None = None) -> pd.DataFrame:
    """One row per (team, day) of a dataset: the daily summary of each team's logs.

    ``teams`` defaults to every team with a climate file. A requested team without one is
    summarised from its daily resources where the dataset has them (``resources_only``) and
    refused otherwise. For AGC2 every team's CO2 dosing is its ``Resources.csv`` CO2_cons, so
    that the Reference team (whose 5-min dosing is also logged) is scored like the others.
    """
    with_climate = source_teams(store, ds.source)
    teams = list(teams) if teams is not None else with_climate
    frames, kinds = [], {}
    for team in teams:
        if team in with_climate:
            d = daily_summary(team_data(store, ds.source, team))
            kinds[team] = "climate"
        elif ds.resources_only:
            d = resources_days(store, ds, team)
            kinds[team] = "resources only"
        else:
            raise DataError(None, f"{ds.name}: team {team!r} has no climate file in the store "
                                  f"(present: {with_climate}) and {ds.name} has no daily "
                                  "resource summary to score it from")
        if ds.name == "agc2":  # every team's dose from the same file
            res = readers.agc2_resources(store, team).set_index("date")["co2_cons"]
            d["co2_dosing"] = d["date"].map(res).astype(float)
        frames.append(d)
    if not frames:
        return pd.DataFrame(columns=["dataset", "source", "team", *UNITS.keys()])
    out = pd.concat(frames, ignore_index=True)
    out.insert(0, "dataset", ds.name)
    out.attrs["units"] = UNITS
    out.attrs["summary"] = kinds
    return out


# ------------------------------------------------------------------ 2. season scores
def _channels(group: str) -> list[str]:
    return group.split("|")


def common_channels(days: pd.DataFrame) -> dict[str, bool]:
    """For each daily input channel: is it logged (finite on >= MIN_CHANNEL_SHARE of the days)
    by *every* team of the frame?"""
    cols = sorted({c for groups in C.DAILY_INPUTS.values() for g in groups for c in _channels(g)})
    out = {}
    for c in cols:
        share = days.groupby("team")[c].apply(lambda s: float(s.notna().mean()))
        out[c] = bool(len(share)) and bool((share >= MIN_CHANNEL_SHARE).all())
    return out


def season_scores(days: pd.DataFrame, crop: str) -> pd.DataFrame:
    """Per team: season mean of each component's daily proxy, its day count, and composites.

    Channels not logged by every team are blanked for all teams first. A component's score is
    NaN for a team with fewer than :data:`MIN_DAYS` days on which its inputs are all logged; a
    composite is NaN when any of its components is.
    """
    common = common_channels(days)
    d = days.copy()
    for c, ok in common.items():
        if not ok:
            d[c] = np.nan
    crop = C.scoring_crop(crop)
    scores = C.score_daily(d, crop)
    rows = []
    for team, idx in d.groupby("team", sort=False).groups.items():
        row = {"team": team}
        for name in C.NAMES:
            ok = C.daily_available(d.loc[idx], name)
            n = int(ok.sum())
            row[f"{name}_days"] = n
            row[name] = float(scores.loc[idx][ok][name].mean()) if n >= MIN_DAYS else np.nan
        for comp, parts in COMPOSITES.items():
            vals = [row[p] for p in parts]
            row[comp] = float(np.sum(vals)) if np.all(np.isfinite(vals)) else np.nan
        rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs["channels"] = common
    return out


def computability(days: pd.DataFrame) -> pd.DataFrame:
    """Per component: the channels it reads, which of them every team logs, and whether the
    component is computable for the dataset (every input group has a logged channel)."""
    common = common_channels(days)
    rows = []
    for name in C.NAMES:
        groups = C.DAILY_INPUTS[name]
        missing = [g for g in groups if not any(common.get(c, False) for c in _channels(g))]
        rows.append({"component": name, "inputs": ", ".join(groups),
                     "computable": not missing,
                     "missing": ", ".join(missing) if missing else ""})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ 3. correlations
def attach_yields(scores: pd.DataFrame, yields: pd.DataFrame, ds: Dataset,
                  column: str = "yield_a") -> pd.DataFrame:
    """Scores with each team's yield; a scored team without a finite yield is refused."""
    y = yields.loc[yields["dataset"] == ds.name].set_index("team")[column]
    missing = [t for t in scores["team"] if t not in y.index or not np.isfinite(y.get(t))]
    if missing:
        raise DataError(None, f"{ds.name}: no {column} for team(s) {missing}; yields are known "
                              f"for {sorted(y.dropna().index)}", column=column)
    out = scores.copy()
    out["yield"] = out["team"].map(y).astype(float)
    return out


SCORES = (*C.NAMES, *COMPOSITES)


def correlations(scored: dict[str, pd.DataFrame], *, seed: int = 0,
                 pooled_over: dict[str, tuple[str, ...]] | None = None,
                 n_boot: int = BOOTSTRAP_RESAMPLES,
                 n_pooled: int = POOLED_RESAMPLES) -> pd.DataFrame:
    """Rank correlation of every score with yield, per dataset and pooled.

    ``scored`` maps a dataset name to its :func:`attach_yields` frame. ``pooled_over`` maps a
    pooled-row label to the datasets it pools (scores and yields z-scored within each dataset;
    only datasets where the score is computable enter). Rows: dataset, score, n, rho,
    p_asymptotic, p_permutation, permutation, ci_low, ci_high, q_bh (over every tested row),
    status (``tested`` or why not).
    """
    rows = []
    for name, df in scored.items():
        for score in SCORES:
            rows.append(_row(name, score, df[score].to_numpy(float), df["yield"].to_numpy(float),
                             seed, n_boot, n_pooled))
    for label, members in (pooled_over or {}).items():
        for score in SCORES:
            xs, ys, used = [], [], []
            for m in members:
                df = scored.get(m)
                if df is None or not np.isfinite(df[score]).all() or len(df) < 3:
                    continue
                xs.append(_z(df[score].to_numpy(float)))
                ys.append(_z(df["yield"].to_numpy(float)))
                used.append(m)
            x = np.concatenate(xs) if xs else np.array([])
            y = np.concatenate(ys) if ys else np.array([])
            r = _row(label, score, x, y, seed, n_boot, n_pooled)
            r["pooled"] = "+".join(used)
            if len(used) < 2:
                r.update(_untested(f"pooling needs >= 2 datasets with this score; have "
                                   f"{used or 'none'}"))
            rows.append(r)
    out = pd.DataFrame(rows)
    tested = out["status"] == "tested"
    out["q_bh"] = np.nan
    out.loc[tested, "q_bh"] = stats.bh_fdr(out.loc[tested, "p_permutation"].to_numpy())
    return out


def _z(v: np.ndarray) -> np.ndarray:
    sd = v.std(ddof=0)
    return (v - v.mean()) / sd if sd > 0 else v * 0.0


def _untested(why: str) -> dict:
    return {"rho": np.nan, "p_asymptotic": np.nan, "p_permutation": np.nan, "permutation": "",
            "ci_low": np.nan, "ci_high": np.nan, "status": why}


def _row(dataset_name, score, x, y, seed, n_boot, n_pooled) -> dict:
    base = {"dataset": dataset_name, "score": score}
    ok = np.isfinite(x) & np.isfinite(y)
    n = int(ok.sum())
    base["n"] = n
    if n < 3:
        return base | _untested(f"{n} team(s) with this score and a yield; needs >= 3")
    if np.ptp(x[ok]) == 0:
        return base | _untested("score is the same for every team")
    r = stats.spearman(x[ok], y[ok], n_resamples=n_pooled, seed=seed)
    lo, hi = stats.bootstrap_ci(x[ok], y[ok], n_resamples=n_boot, seed=seed)
    return base | {"rho": r.rho, "p_asymptotic": r.p_asymptotic, "p_permutation": r.p_permutation,
                   "permutation": r.permutation, "ci_low": lo, "ci_high": hi, "status": "tested"}


def why_not_computable(comput: pd.DataFrame, dataset_name: str, score: str) -> str:
    """Why ``score`` is missing for a dataset, from :func:`computability` rows (``dataset``
    column added): the input groups no channel of which every team logs."""
    parts = COMPOSITES.get(score, (score,))
    c = comput[(comput["dataset"] == dataset_name) & comput["component"].isin(parts)]
    bad = c[~c["computable"]]
    if bad.empty:
        return ""
    what = "; ".join(f"{r.component} lacks {r.missing}" for r in bad.itertuples())
    return f"not computable here, no channel logged by every team ({what})"
