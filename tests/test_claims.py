"""The claims registry: verdicts computed from committed tables, and the README kept current."""
import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from glaudit import claims, paths, reproduce


def test_readme_results_table_matches_the_committed_tables():
    table = claims.evaluate(paths.TABLES)
    block = claims.readme_block((paths.ROOT / "README.md").read_text())
    assert block is not None, "README has no results block"
    assert block == claims.results_markdown(table), (
        "README results table is out of date: run the paper profile's 12_claims "
        "(glaudit reproduce --profile paper --only 12_claims)")


def test_committed_claims_csv_is_the_registry_on_the_committed_tables():
    committed = pd.read_csv(paths.TABLES / "claims.csv").fillna("")
    fresh = claims.evaluate(paths.TABLES).fillna("")
    assert list(committed["id"]) == list(fresh["id"])
    assert list(committed["verdict"]) == list(fresh["verdict"])


def test_every_claim_names_a_committed_artifact_and_a_notebook():
    ids = {e["id"] for k in ("figures", "tables")
           for e in json.loads((paths.ROOT / k / "manifest.json").read_text())}
    stems = {p.stem for p in reproduce.notebooks()}
    for c in claims.REGISTRY.values():
        assert c.artifact in ids, (c.id, c.artifact)
        assert c.notebook in stems, (c.id, c.notebook)
        assert c.claim and c.rule


def test_no_claim_is_untestable_because_its_table_is_missing():
    t = claims.evaluate(paths.TABLES)
    assert not t["reason"].str.contains(r"\.csv not made").any()


def _copy_tables(tmp_path, names):
    for n in names:
        shutil.copy(paths.TABLES / f"{n}.csv", tmp_path / f"{n}.csv")
    return tmp_path


def test_a_verdict_changes_when_its_input_crosses_the_tolerance(tmp_path):
    d = _copy_tables(tmp_path, ["tab_500k", "tab_calibration_first_gates", "S12_co2_timing"])
    before = claims.evaluate(d).set_index("id")["verdict"]
    assert before["learnability.component_tomato.margin"] == claims.HOLDS
    t = pd.read_csv(d / "tab_500k.csv")
    row = t["config"] == "Component-reward tomato"
    se = float(t.loc[row, "margin_sd"].iloc[0]) / 3 ** 0.5
    t.loc[row, "margin_vs_scalar"] = 4.2 * se  # inside the t(2) interval: 4.30 se
    t.to_csv(d / "tab_500k.csv", index=False)
    g = pd.read_csv(d / "tab_calibration_first_gates.csv")
    g["delta_J"] = g["delta_J"].abs() + 0.01  # every window improves
    g["candidate_T_rmse"] = g["default_T_rmse"]  # and none worsens
    g.to_csv(d / "tab_calibration_first_gates.csv", index=False)
    after = claims.evaluate(d).set_index("id")["verdict"]
    assert after["learnability.component_tomato.margin"] == claims.INCONCLUSIVE
    assert before["calibration.gate"] == claims.CONTRADICTED
    assert after["calibration.gate"] == claims.HOLDS
    assert after["calibration.delta_J"] == claims.HOLDS
    # one replay gives no noise estimate: never holds, whatever its sign
    assert after["co2_timing.seed42.contrast"] == claims.INCONCLUSIVE
    assert after["bridge.agc1.composite"] == claims.UNTESTABLE  # its table is not in d


def _iv(est, lo, hi):
    return claims.Interval(est, lo, hi, "test interval")


def test_direction_rule_reads_the_interval_not_the_point():
    D = claims.direction
    assert D(_iv(0.5, 0.1, 0.9), 0.2, "x", comparable=False).verdict == claims.HOLDS
    assert D(_iv(-0.5, -0.9, -0.1), 0.2, "x", comparable=False).verdict == claims.CONTRADICTED
    assert D(_iv(0.5, -0.1, 1.1), 0.2, "x", comparable=False).verdict == claims.INCONCLUSIVE
    # a comparable scale: an interval that holds zero but rules out the preprint's effect
    assert D(_iv(0.001, -0.015, 0.016), 0.183, "x", comparable=True).verdict == \
        claims.CONTRADICTED
    assert D(_iv(0.001, -0.015, 0.016), 0.183, "x", comparable=False).verdict == \
        claims.INCONCLUSIVE
    assert D(_iv(0.011, -0.011, 0.034), 0.011, "x", comparable=True).verdict == \
        claims.INCONCLUSIVE
    # no interval (one seed): never holds
    assert D(_iv(0.5, np.nan, np.nan), 0.2, "x", comparable=False).verdict == \
        claims.INCONCLUSIVE


def test_t_interval_uses_the_t_quantile_of_its_degrees_of_freedom():
    iv = claims.t_interval(0.0113, 0.0052, 2, "3 seeds")
    assert iv.high == pytest.approx(0.0113 + 4.303 * 0.0052, rel=1e-3)
    assert claims.direction(iv, 0.011, "uCO2", comparable=True).verdict == claims.INCONCLUSIVE
    iv = claims.mean_interval([1.0, 2.0, 3.0, 4.0], "x")
    assert (iv.low, iv.high) == pytest.approx((2.5 - 3.182 * 0.6455, 2.5 + 3.182 * 0.6455),
                                              rel=1e-3)
    assert not claims.t_interval(1.0, np.nan, 2, "x").finite
    w = claims.welch_interval(1.0, 1.0, 1.0, 3, 3, "x")
    assert w.high - w.estimate == pytest.approx(2.776 * (2 / 3) ** 0.5, rel=1e-3)  # df 4


def test_the_preprints_own_ablation_is_not_a_direction_at_its_noise():
    """Table S1's 'No gated CO2 term' (-0.764) with the preprint's own SDs over 3 seeds each."""
    from glaudit import preprint as PP

    r, full = PP.S1["No gated CO2 term"], PP.S1["Full component-reward tomato"]
    iv = claims.welch_interval(r[2], r[1], full[1], 3, 3, "preprint S1")
    assert claims.direction(iv, r[2], "x", comparable=False).verdict == claims.INCONCLUSIVE


def test_equivalence_needs_the_whole_interval_inside_the_margin():
    E = claims.equivalence
    assert E(_iv(-0.004, -0.012, 0.004), 0.02, "x", "").verdict == claims.HOLDS
    assert E(_iv(0.0, -0.05, 0.05), 0.02, "x", "").verdict == claims.INCONCLUSIVE  # noisier
    assert E(_iv(0.1, 0.05, 0.15), 0.02, "x", "").verdict == claims.CONTRADICTED


def test_a_correlation_holds_only_when_its_permutation_p_is_small():
    C = claims.correlation
    assert C(0.60, 0.24, -0.09, 1.0, 0.829, 6, "x").verdict == claims.INCONCLUSIVE
    assert C(0.90, 0.01, 0.5, 1.0, 0.829, 6, "x").verdict == claims.HOLDS
    assert C(-0.14, 0.80, -1.0, 0.7, 0.771, 6, "x").verdict == claims.CONTRADICTED
    assert C(-0.90, 0.01, -1.0, -0.5, 0.829, 6, "x").verdict == claims.CONTRADICTED


def test_near_bounds_claim_is_judged_against_chance(tmp_path):
    t = pd.DataFrame({"parameter": [f"p{i}" for i in range(12)],
                      "at_or_near_bound": ["upper"] + ["-"] * 11})
    t.to_csv(tmp_path / "S14_near_bounds.csv", index=False)
    one = claims.evaluate(tmp_path).set_index("id").loc["calibration.near_bounds", "verdict"]
    t["at_or_near_bound"] = ["upper"] * 5 + ["-"] * 7
    t.to_csv(tmp_path / "S14_near_bounds.csv", index=False)
    five = claims.evaluate(tmp_path).set_index("id").loc["calibration.near_bounds", "verdict"]
    assert (one, five) == (claims.INCONCLUSIVE, claims.HOLDS)


def test_calibration_counts_windows_not_window_policy_pairs(tmp_path):
    d = _copy_tables(tmp_path, ["tab_calibration_first_gates"])
    g = pd.read_csv(d / "tab_calibration_first_gates.csv")
    windows = g[g.context != "Mean"].context.str.rsplit("/", n=1).str[0].nunique()
    v = claims.evaluate(d).set_index("id").loc["calibration.gate", "ours"]
    assert f"/{windows} windows" in v and windows == (len(g) - 1) // 2


def test_an_error_inside_a_judge_fails_the_evaluation(tmp_path):
    d = _copy_tables(tmp_path, ["tab_500k"])
    t = pd.read_csv(d / "tab_500k.csv").rename(columns={"margin_sd": "margin_sdev"})
    t.to_csv(d / "tab_500k.csv", index=False)
    with pytest.raises(KeyError, match="margin_sd"):
        claims.evaluate(d)


def test_every_verdict_is_in_the_vocabulary_and_holds_never_spans_zero():
    t = claims.evaluate(paths.TABLES)
    assert set(t["verdict"]) <= set(claims.VERDICTS)
    assert len(t) >= 70
    for r in t[t.verdict == claims.HOLDS].itertuples():
        m = re.search(r"\[([-+][\d.]+), ([-+][\d.]+)\]", r.ours)
        if m and "rho" not in r.ours:  # an interval of a direction or a tie
            lo, hi = float(m.group(1)), float(m.group(2))
            # a tie, or a claim that the sign is not established, holds with zero inside
            assert not (lo < 0 < hi) or "equivalence" in r.rule or "holds zero" in r.rule, r.id


def test_claims_cli_prints_json_records(capsys):
    from glaudit.cli import main

    assert main(["claims", "--json", "--notebook", "02_learnability"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert recs and {r["notebook"] for r in recs} == {"02_learnability"}
    assert set(claims.COLUMNS) <= set(recs[0])


def test_claim_ids_are_unique_and_registration_refuses_a_duplicate():
    c = next(iter(claims.REGISTRY.values()))
    with pytest.raises(ValueError, match="twice"):
        claims.register(c)


@pytest.mark.parametrize("direction", [-1.0, 1.0, "alternating"])
def test_no_verdict_moves_within_the_declared_reproduction_tolerances(tmp_path, direction):
    """Every cell that may move on another machine (glaudit.tolerances), moved to the edge of
    its tolerance (all up, all down, or alternating), changes no claim's verdict."""
    from glaudit.tolerances import TOLERANCES, tolerance

    moved = tmp_path / "tables"
    shutil.copytree(paths.TABLES, moved)
    for table, columns in TOLERANCES.items():
        f = pd.read_csv(moved / table, dtype=str, keep_default_na=False)
        for i in range(len(f)):
            row = f.iloc[i].to_dict()
            sign = (1.0 if i % 2 else -1.0) if direction == "alternating" else direction
            for column in columns:
                try:
                    v = float(row[column])
                except ValueError:  # text (a count like 10/40, a name): exact, not moved
                    continue
                f.loc[i, column] = reproduce.format_number(
                    v + sign * tolerance(table, column, row))
        f.to_csv(moved / table, index=False)
    before = claims.evaluate(paths.TABLES).set_index("id")["verdict"]
    after = claims.evaluate(moved).set_index("id")["verdict"]
    assert after.to_dict() == before.to_dict()
