"""Team yields per edition, with explicit definitions.

Main ranking: class-A yield in kg m-2 over the whole trial; sensitivity: class A + B.

* AGC1 cucumber: last row of the cumulative ``ProdA_cum`` / ``ProdB_cum`` (kg m-2).
* AGC2 cherry tomato: Σ of per-harvest ``ProdA`` / ``ProdB`` (kg m-2) over harvests on or
  after the trial start (2019-12-16); Reference's stray row dated 2019-02-14 is excluded.
* AGC3 lettuce (experiment 1): class-A fresh weight per m² at final harvest = Σ fresh weight
  of plants marked class A / number of sampled plants × plant density on the harvest day
  (plants m-2), in kg m-2 (A+B: plants of class A or B).
* AGC4 dwarf tomato: no harvest table in the registry; teams appear when one is added.
"""
from __future__ import annotations

import pandas as pd

from glaudit.data import readers
from glaudit.data.store import DataStore

AGC2_TRIAL_START = pd.Timestamp("2019-12-16")
DEFINITIONS = {
    "agc1": "<team>/Production.csv: last cumulative ProdA_cum (A+B: + ProdB_cum), kg m-2",
    "agc2": "<team>/Production.csv: sum of per-harvest ProdA from 2019-12-16 (A+B: + ProdB), "
            "kg m-2",
    "agc3": "exp. 1 <team>/GreenhouseCrop_<date>.csv and PlantDensity.csv: final-harvest class-A "
            "fresh weight (g) / sampled plants x plant density (plants m-2) / 1000, kg m-2 "
            "(A+B: classes A or B)",
}


def team_yields(store: DataStore) -> pd.DataFrame:
    """One row per team with data: dataset, crop, team, yield_a, yield_ab (kg m-2), rank."""
    rows = []
    for team in readers.AGC1_TEAMS:
        if store.has(f"agc1/{team}/Production.csv"):
            p = readers.agc1_production(store, team).dropna(subset=["prod_a_cum"])
            last = p.iloc[-1]
            rows.append(("agc1", "cucumber", team, last.prod_a_cum,
                         last.prod_a_cum + last.prod_b_cum, len(p), ""))
    for team in readers.AGC2_TEAMS:
        if store.has(f"agc2/{team}/Production.csv"):
            p = readers.agc2_production(store, team)
            early = p["date"] < AGC2_TRIAL_START
            q = p.loc[~early]
            note = f"{int(early.sum())} row(s) before trial start excluded" if early.any() else ""
            rows.append(("agc2", "cherry_tomato", team, q.prod_a.sum(),
                         q.prod_a.sum() + q.prod_b.sum(), len(q), note))
    for team in readers.AGC3_TEAMS:
        # files absent: no row (a corrupt file raises)
        if not readers.agc3_harvest_present(store, team):
            continue
        crop = readers.agc3_crop(store, team)
        dens = readers.agc3_plant_density(store, team)
        day = crop["harvest_date"].iloc[0]
        d = dens.loc[dens["date"] <= day, "plant_density"]
        density = float(d.iloc[-1]) if len(d) else float("nan")
        n = len(crop)
        a = crop.loc[crop["class_a"], "fresh_weight"].sum() / n * density / 1000.0
        ab = crop.loc[crop["class_a"] | crop["class_b"], "fresh_weight"].sum() / n * density / 1e3
        rows.append(("agc3", "lettuce", team, a, ab, n,
                     f"harvest {day.date()}, {density:g} plants m-2"))
    df = pd.DataFrame(rows, columns=["dataset", "crop", "team", "yield_a", "yield_ab",
                                     "n_records", "note"])
    df["rank_a"] = df.groupby("dataset")["yield_a"].rank(ascending=False, method="min").astype(int)
    df["rank_ab"] = (df.groupby("dataset")["yield_ab"].rank(ascending=False, method="min")
                     .astype(int))
    df["definition"] = df["dataset"].map(DEFINITIONS)
    df.attrs["units"] = {"yield_a": "kg m-2", "yield_ab": "kg m-2"}
    return df.sort_values(["dataset", "rank_a"]).reset_index(drop=True)
