"""The facility table: documented facts with their sources, facts derived from the logs
(glaudit.data.facilities, ``glaudit facilities``)."""
import json

import pytest

from glaudit import cli
from glaudit.data import facilities as F
from glaudit.errors import DataError


def test_every_documented_fact_names_its_source_and_a_fact_without_one_is_refused(tmp_path):
    doc = F.documented()
    assert (doc["source_of_value"].str.len() > 10).all()
    assert {"floor_area", "growing_area", "lamps", "heating_circuits"} <= set(doc["fact"])
    bad = tmp_path / "facilities.csv"
    bad.write_text("source,team,fact,value,unit,source_of_value\nagc1,*,floor_area,96,m2,\n")
    with pytest.raises(DataError, match="without its source"):
        F.documented(bad)
    bad.write_text("source,team,fact,value\nagc1,*,floor_area,96\n")
    with pytest.raises(DataError, match="missing columns"):
        F.documented(bad)


def test_a_named_team_overrides_its_sources_general_row():
    rows = F.for_team(F.documented(), "agc3-exp1", "Reference")
    par = rows[rows["fact"] == "lamp_par_documented"]
    assert list(par["value"]) == ["150"]
    other = F.for_team(F.documented(), "agc3-exp1", "Koala")
    assert list(other[other["fact"] == "lamp_par_documented"]["value"]) == ["270"]


def test_lamp_power_and_heating_energy_are_derived_from_the_logs(store):
    t = F.facilities(store, ["agc1", "agc2"]).set_index(["source", "team", "fact"])
    # AGC1: daily lamp electricity over lamp hours gives the documented 187 / 1.6 W m-2
    for team in ("AiCU", "Sonoma"):
        power = t.loc[("agc1", team, "lamp_power")]
        assert power["value"] == pytest.approx(116.875, rel=0.01) and power["days"] > 80
        assert power["basis"] == "logs" and "documented 116.875" in power["note"]
    # AGC2 Reference: below the documented HPS + LED total; the logs' value is used
    power = t.loc[("agc2", "Reference", "lamp_power")]
    assert 120 < power["value"] < 140 and "the logs' value is used" in power["note"]
    # AGC2's Heat_cons is the datasets' own pipe formula, day by day
    ratio = t.loc[("agc2", "Reference", "heating_energy_ratio")]
    assert ratio["value"] == pytest.approx(1.0, abs=0.01) and ratio["days"] > 150
    assert "t_pipe_grow" in t.loc[("agc2", "Reference", "logged_inputs")]["value"]
    assert t.loc[("agc1", "AiCU", "growing_area")]["basis"] == "not documented"


def test_cli_facilities_json_and_text(mirror, capsys):
    assert cli.main(["facilities", "--source", str(mirror), "--sources", "agc4", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows and set(rows[0]) == set(F.COLUMNS)
    assert {r["team"] for r in rows} == {"Trigger"}
    assert cli.main(["facilities", "--source", str(mirror), "--sources", "agc4"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("agc4 / Trigger") and "logged_inputs" in out and "[" in out
    assert cli.main(["facilities", "--source", str(mirror), "--sources", "agc9"]) == 2
