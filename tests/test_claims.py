"""The claims registry: verdicts computed from committed tables, and the README kept current."""
import json
import shutil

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
    d = _copy_tables(tmp_path, ["tab_500k", "S7_calibration_first_gates", "S12_co2_timing"])
    before = claims.evaluate(d).set_index("id")["verdict"]
    assert before["learnability.component_tomato.margin"] == claims.HOLDS
    t = pd.read_csv(d / "tab_500k.csv")
    row = t["config"] == "Component-reward tomato"
    se = float(t.loc[row, "margin_sd"].iloc[0]) / 3 ** 0.5
    t.loc[row, "margin_vs_scalar"] = 1.9 * se  # just inside 2 se
    t.to_csv(d / "tab_500k.csv", index=False)
    t2 = pd.read_csv(d / "S12_co2_timing.csv")
    t2.loc[t2.replay_seed == 456, "contrast_margin"] = 0.01  # now the preprint's sign
    t2.to_csv(d / "S12_co2_timing.csv", index=False)
    g = pd.read_csv(d / "S7_calibration_first_gates.csv")
    g.loc[g.gate == "calibration-first gate", "passed"] = True
    g.to_csv(d / "S7_calibration_first_gates.csv", index=False)
    after = claims.evaluate(d).set_index("id")["verdict"]
    assert after["learnability.component_tomato.margin"] == claims.DIFFERS
    assert before["co2_timing.seed456.contrast"] == claims.DIFFERS
    assert after["co2_timing.seed456.contrast"] == claims.HOLDS
    assert before["calibration.gate"] == claims.DIFFERS and after["calibration.gate"] == claims.HOLDS
    assert after["bridge.agc1.composite"] == claims.UNTESTABLE  # its table is not in d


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
