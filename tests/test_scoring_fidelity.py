"""AGC log scoring (08_agc_scoring) and shallow-tree rule fidelity (09_rule_fidelity)."""
import numpy as np
import pandas as pd
import pytest

from glaudit import components as C
from glaudit import fidelity as F
from glaudit import scoring as S
from glaudit.data.daily import UNITS
from glaudit.errors import DataError


# ------------------------------------------------------------------ scoring
def _days(teams=("a", "b", "c", "d"), n=10, drop=None, seed=0):
    """Synthetic daily summaries; ``drop`` = (team, column) left unlogged."""
    rng = np.random.default_rng(seed)
    rows = []
    for i, t in enumerate(teams):
        for k in range(n):
            r = {c: np.nan for c in UNITS}
            r.update(team=t, date=pd.Timestamp("2020-01-01") + pd.Timedelta(days=k),
                     t_air_day=21 + i * 0.5 + rng.normal(0, 0.2), t_air_night=18.5 + i * 0.3,
                     t_air_mean=20.0 + i * 0.4, rh_mean=75.0 - i, co2_day_mean=700.0,
                     co2_dosing=0.1 + 0.02 * i, vent_mean=10.0 + i, screen_day_mean=20.0,
                     screen_night_mean=80.0, lamp_hours=6.0 + i, pipe_excess=10.0,
                     heat_energy=np.nan, lamp_kwh=np.nan, radiation_sum=4.0 + k % 3,
                     t_out_mean=8.0)
            rows.append(r)
    d = pd.DataFrame(rows)
    if drop:
        d.loc[d.team == drop[0], drop[1]] = np.nan
    return d


def test_a_channel_one_team_lacks_is_dropped_for_every_team():
    full = S.season_scores(_days(), "cherry_tomato")
    assert full[list(C.NAMES)].notna().all().all()
    part = S.season_scores(_days(drop=("b", "vent_mean")), "cherry_tomato")
    for name in ("temperature_direction", "co2_direction"):  # both read vent_mean
        assert part[name].isna().all(), name
    assert part["humidity_vpd"].notna().all() and part["composite"].isna().all()
    assert not S.common_channels(_days(drop=("b", "vent_mean")))["vent_mean"]


def test_too_few_logged_days_give_no_score():
    d = _days(n=S.MIN_DAYS - 1)
    assert S.season_scores(d, "cucumber")[list(C.NAMES)].isna().all().all()


def test_a_scored_team_without_a_yield_is_refused_by_name():
    sc = S.season_scores(_days(), "cherry_tomato")
    y = pd.DataFrame({"dataset": "agc2", "team": ["a", "b", "c"], "yield_a": [1.0, 2.0, 3.0]})
    with pytest.raises(DataError, match=r"team\(s\) \['d'\]"):
        S.attach_yields(sc, y, S.DATASETS["agc2"])
    y.loc[len(y)] = ("agc2", "d", np.nan)
    with pytest.raises(DataError, match="'d'"):
        S.attach_yields(sc, y, S.DATASETS["agc2"])


def test_correlations_rank_yield_and_pool_after_z_scoring():
    sc = S.season_scores(_days(teams=tuple("abcdef")), "cherry_tomato")
    y = pd.DataFrame({"dataset": "agc2", "team": list("abcdef"),
                      "yield_a": sc["temperature_comfort"].rank().to_numpy() * 2.0})
    one = S.attach_yields(sc, y, S.DATASETS["agc2"])
    other = one.assign(yield_=0).drop(columns="yield_")
    other["yield"] = -other["yield"] + 100  # a second dataset with the opposite ranking
    out = S.correlations({"agc2": one, "agc1": other}, n_boot=199, n_pooled=999,
                         pooled_over={"pooled": ("agc1", "agc2"), "alone": ("agc2",)})
    r = out.set_index(["dataset", "score"])
    assert r.loc[("agc2", "temperature_comfort"), "rho"] == pytest.approx(1.0)
    assert r.loc[("agc2", "temperature_comfort"), "permutation"] == "exact"
    assert r.loc[("agc1", "temperature_comfort"), "rho"] == pytest.approx(-1.0)
    pooled = r.loc[("pooled", "temperature_comfort")]
    assert pooled["n"] == 12 and abs(pooled["rho"]) < 0.5 and pooled["status"] == "tested"
    assert r.loc[("alone", "temperature_comfort"), "status"].startswith("pooling needs")
    tested = out[out.status == "tested"]
    assert tested["q_bh"].notna().all() and (tested["q_bh"] >= tested["p_permutation"]).all()
    again = S.correlations({"agc2": one, "agc1": other}, n_boot=199, n_pooled=999,
                           pooled_over={"pooled": ("agc1", "agc2")})
    pd.testing.assert_frame_equal(again, S.correlations(
        {"agc2": one, "agc1": other}, n_boot=199, n_pooled=999,
        pooled_over={"pooled": ("agc1", "agc2")}))


def test_agc_logs_give_six_scored_agc1_teams_and_agc2_resource_components(store):
    from glaudit.data.yields import team_yields

    y = team_yields(store)
    ds = S.DATASETS["agc2"]
    days = S.team_days(store, ds, S.teams_with_yields(y, ds))
    assert sorted(days.attrs["summary"].values()).count("resources only") == 5
    comp = S.computability(days).set_index("component")["computable"]
    assert comp["light"] and comp["actuation_proxy"] and not comp["co2_direction"]
    sc = S.attach_yields(S.season_scores(days, ds.crop), y, ds)
    assert len(sc) == 6 and sc["actuation_proxy"].notna().all()
    assert sc["co2_direction"].isna().all()


# ------------------------------------------------------------------ rule fidelity
def _trace(rule, n_days=6, seasons=(120, 180), seed=0):
    rng = np.random.default_rng(seed)
    frames = []
    for sd in seasons:
        n = n_days * 96
        hour = (np.arange(1, n + 1) * 0.25) % 24
        rad = np.clip(400 * np.sin(np.pi * (hour - 6) / 12), 0, None) * rng.uniform(0.3, 1, n)
        df = pd.DataFrame({"start_day": sd, "step": np.arange(n), "hour": hour,
                           "t_air": rng.normal(20, 2, n), "rh_air": rng.uniform(60, 90, n),
                           "co2_air": rng.normal(600, 80, n), "radiation": rad,
                           "t_out": rng.normal(10, 4, n), "rh_out": rng.uniform(50, 100, n),
                           "wind": rng.uniform(0, 8, n)})
        for c in F.ACTUATORS:
            df[c] = rule(df, rng)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _shallow_rule(df, rng):
    return np.where(df["radiation"] > 150, 0.9, np.where(df["t_out"] < 8, 0.6, 0.1))


def test_a_policy_following_a_shallow_rule_is_recovered_and_noise_is_not():
    d = F.design(_trace(_shallow_rule))
    ruled = F.fit_channel(d, "thscr")
    assert ruled.r2 > 0.99 and ruled.top_feature in ("radiation", "par_total")
    noise = F.fit_channel(F.design(_trace(lambda df, rng: rng.uniform(0, 1, len(df)))), "lamp")
    assert noise.r2 < 0.05 and not noise.near_constant


def test_design_uses_the_state_before_the_step_and_drops_each_seasons_first_step():
    t = _trace(_shallow_rule, n_days=1)
    d = F.design(t)
    assert len(d) == len(t) - 2
    first = t[t.start_day == 120]
    assert d["t_air"].iloc[0] == first["t_air"].iloc[0]  # row 1 sees row 0's state
    assert d["radiation"].iloc[0] == first["radiation"].iloc[1]


def test_a_constant_channel_is_marked_and_a_trace_without_weather_refused():
    d = F.design(_trace(lambda df, rng: np.full(len(df), 0.5)))
    f = F.fit_channel(d, "blscr")
    assert f.near_constant and np.isnan(f.r2)
    with pytest.raises(DataError, match="rh_out"):
        F.design(_trace(_shallow_rule).drop(columns="rh_out"))


def test_summarise_pairs_seeds_for_the_delta():
    fits = []
    for cfg, r2 in (("component", 0.8), ("scalar", 0.6)):
        for s, jitter in ((1, 0.0), (2, 0.02), (3, -0.02)):
            for ch in F.ACTUATORS:
                fits.append({"config": cfg, "seed": s, "channel": ch, "r2": r2 + jitter,
                             "top_feature": "radiation", "variance": 0.1,
                             "near_constant": False})
    out = F.summarise(pd.DataFrame(fits)).set_index("channel")
    assert out.loc["lamp", "delta_r2"] == pytest.approx(0.2)
    assert out.loc["lamp", "delta_r2_se"] == pytest.approx(0.0, abs=1e-12)
    assert out.loc["lamp", "top_component"] == "radiation" and out.loc["lamp", "n_seeds"] == 3


def test_a_trace_written_before_the_weather_columns_is_re_made(tmp_path):
    from glaudit.train import trace_is_current

    p = tmp_path / "trace.csv.gz"
    assert not trace_is_current(p)
    pd.DataFrame({"step": [0], "radiation": [1.0]}).to_csv(p, index=False)
    assert not trace_is_current(p)
    pd.DataFrame({"step": [0], "rh_out": [80.0], "wind": [2.0]}).to_csv(p, index=False)
    assert trace_is_current(p)


def test_the_preprint_gate_needs_improvement_on_most_contexts_and_the_guard():
    from types import SimpleNamespace

    from glaudit import gates

    def res(delta_j, worse_t):
        ctx = [f"agc2/T{i}/d001/impute" for i in range(len(delta_j))]
        default = pd.DataFrame({"context": ctx, "validation_J": 2.0, "validation_rmse_t": 1.0,
                                "validation_rmse_rh": 5.0, "validation_rmse_co2": 100.0,
                                "validation_rmse_pipe": 3.0})
        ev = default.copy()
        ev["validation_J"] = 2.0 - np.asarray(delta_j)
        ev["validation_rmse_t"] = 1.0 + np.asarray(worse_t)
        ev["candidate"] = 1
        ev["guard_ok"] = np.asarray(worse_t) <= 1.0
        return SimpleNamespace(default=default, evaluations=ev, selected=1)

    assert gates.preprint_gate(res([0.1, 0.2, -0.1], [0.0, 0.5, 0.9])).passed
    assert not gates.preprint_gate(res([0.1, -0.2, -0.1], [0.0, 0.0, 0.0])).passed  # 1/3 improve
    g = gates.preprint_gate(res([0.1, 0.2, 0.3], [0.0, 1.2, 0.0]))  # guard fails on one
    assert not g.passed and not g.guard_passed and "guard fails" in g.reason


def test_failures_counts_cut_seasons_and_nonfinite_rows():
    from glaudit import fidelity as F

    health = {("scalar", 1): {"rows": 300, "nonfinite_rows": 0},
              ("scalar", 2): {"rows": 190, "nonfinite_rows": 3},   # one season of 100 cut short
              ("component", 1): {"rows": 300, "nonfinite_rows": 0}}
    planned = dict.fromkeys(health, 300)
    season = dict.fromkeys(health, 100)
    assert F.failures(health, planned, season, "scalar") == 1 + 3
    assert F.failures(health, planned, season, "component") == 0
