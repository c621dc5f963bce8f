"""The one cache layer (glaudit.runcache): keys, records, atomic JSON entries, and the
committed entries found under the keys of the current code."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from glaudit import paths, runcache
from glaudit.errors import ConfigError


def _strict(text: str):
    """Parse as standard JSON (no NaN / Infinity tokens)."""
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def test_save_then_load_returns_the_payload_and_records_its_provenance(tmp_path, monkeypatch):
    monkeypatch.setenv("GLAUDIT_COMMAND", "glaudit reproduce --profile smoke")
    config = {"contexts": ["a/b/d001/impute"], "spec": {"seed": 3}, "code": "abc"}
    assert runcache.load("kind", config, tmp_path) is None
    path = runcache.save("kind", config, {"x": 1.5, "gap": float("nan"), "n": np.int64(2)},
                         tmp_path)
    assert path == tmp_path / "kind" / f"{runcache.key(config)}.json"
    assert runcache.load("kind", config, tmp_path) == {"x": 1.5, "gap": None, "n": 2}
    body = _strict(path.read_text())  # standard JSON: NaN is written as null
    rec = body[runcache.RECORD]
    assert rec["config"] == config and rec["command"] == "glaudit reproduce --profile smoke"
    assert {"commit", "versions", "created"} <= set(rec) and "numpy" in rec["versions"]
    assert runcache.entry_record("kind", config, tmp_path) == rec
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary left behind


def test_the_key_follows_every_field_of_the_configuration():
    base = {"a": 1, "b": [1, 2], "code": "x"}
    assert runcache.key(base) == runcache.key(dict(reversed(list(base.items()))))
    for changed in ({**base, "a": 2}, {**base, "b": [2, 1]}, {**base, "code": "y"}):
        assert runcache.key(changed) != runcache.key(base)


def test_a_corrupt_entry_is_reported_and_rebuilt(tmp_path, caplog):
    config = {"k": 1}
    target = runcache.path("kind", config, tmp_path)
    target.parent.mkdir(parents=True)
    for corrupt in ('{"truncated": ', "[1, 2]", "\x00\x00"):
        target.write_text(corrupt)
        with caplog.at_level("WARNING", logger="glaudit"):
            assert runcache.load("kind", config, tmp_path) is None  # recompute, never fatal
        assert target.name in caplog.text and "recomputing" in caplog.text
        caplog.clear()
    runcache.save("kind", config, {"x": 1}, tmp_path)  # the recomputed entry replaces it
    assert runcache.load("kind", config, tmp_path) == {"x": 1}


def test_the_record_field_is_reserved(tmp_path):
    with pytest.raises(ValueError, match=runcache.RECORD):
        runcache.save("kind", {"k": 1}, {runcache.RECORD: 1}, tmp_path)


def test_frames_round_trip_exactly_through_json():
    df = pd.DataFrame({"context": ["a", "b", "c"], "ok": [True, False, True],
                       "error": ["", "solver", ""], "J": [1 / 3, np.nan, 2.0 ** -40],
                       "candidate": np.array([0, 1, 2], dtype="int64")})
    back = runcache.frame_from_json(json.loads(json.dumps(runcache.frame_to_json(df))))
    pd.testing.assert_frame_equal(back, df, check_exact=True)


def test_a_search_result_round_trips_through_its_json_payload():
    from glaudit import calibrate as K

    f = pd.DataFrame({"context": ["a"], "ok": [True], "scoring_J": [0.1 + 0.2]})
    res = K.SearchResult(f, f.assign(candidate=0), pd.DataFrame({"candidate": [0]}), 0,
                         [{46: 30.0, 108: 3900.0}], gate_passed=False)
    back = K.SearchResult.from_json(json.loads(json.dumps(res.to_json())))
    pd.testing.assert_frame_equal(back.evaluations, res.evaluations, check_exact=True)
    assert back.candidates == res.candidates and back.selected == 0 and not back.gate_passed


def test_the_cli_records_its_command_line_and_restores_the_environment(monkeypatch, capsys):
    import os

    from glaudit import cli

    monkeypatch.delenv("GLAUDIT_COMMAND", raising=False)
    seen = {}
    monkeypatch.setattr(cli, "_main", lambda a: seen.setdefault("cmd", os.environ["GLAUDIT_COMMAND"]) and 0)
    cli.main(["effects", "--json"])
    assert seen["cmd"] == "glaudit effects --json" and "GLAUDIT_COMMAND" not in os.environ


COMMITTED = paths.ROOT / "runs"


@pytest.mark.parametrize("kind", ["calibration", "calibration_de", "diagnoses", "discoveries"])
def test_committed_entries_are_named_by_their_recorded_configuration(kind):
    """Each committed entry is named by its configuration and says how to recompute it: the
    glaudit command that made it, or, where a helper calling the same functions made it
    (``made_by``), the glaudit command that recomputes it (``reproduce_with``)."""
    files = sorted((COMMITTED / kind).glob("*.json"))
    assert files, f"no committed {kind} entries"
    for f in files:
        rec = _strict(f.read_text())[runcache.RECORD]
        assert runcache.key(rec["config"]) == f.stem, f
        assert rec["commit"] and rec["command"], f
        if not rec["command"].startswith("glaudit "):
            assert rec.get("made_by") and rec.get("reproduce_with", "").startswith(
                "glaudit reproduce "), f


def test_committed_diagnoses_and_searches_are_current():
    """The committed diagnoses and differential-evolution searches were made by the code of
    today (their recorded source fingerprints are the current ones), with the paper
    profile's settings, so notebook 11 finds them under the keys it computes."""
    from glaudit.gap.studies import season as S
    from glaudit.gap.settings import Settings
    from glaudit.provenance import code_fingerprint

    want = code_fingerprint(S.ENGINE)
    for f in (COMMITTED / "diagnoses").glob("*.json"):
        cfg = json.loads(f.read_text())[runcache.RECORD]["config"]
        assert cfg["code"] == want, f
        assert cfg["settings"] == json.loads(json.dumps(Settings().identity())), f
    want = code_fingerprint("glaudit.gap.studies.calibration")
    for f in (COMMITTED / "calibration_de").glob("*.json"):
        assert json.loads(f.read_text())[runcache.RECORD]["config"]["code"] == want, f


def test_rekey_moves_an_entry_keeping_its_record_and_saying_why(tmp_path):
    old_cfg, new_cfg = {"a": 1, "code": "old"}, {"a": 1, "code": "new"}
    old = runcache.save("kind", old_cfg, {"x": 1.0, "verdict": {"effect": "leakage"}}, tmp_path)
    before = runcache.entry_record("kind", old_cfg, tmp_path)
    new = runcache.rekey("kind", old, new_cfg, "behaviour-neutral here",
                         update={"extra": []}, cache=tmp_path)
    assert not old.exists() and new == runcache.path("kind", new_cfg, tmp_path)
    assert runcache.load("kind", new_cfg, tmp_path) == {"x": 1.0, "extra": [],
                                                        "verdict": {"effect": "leakage"}}
    rec = runcache.entry_record("kind", new_cfg, tmp_path)
    assert rec["config"] == new_cfg and rec["commit"] == before["commit"]
    assert rec["created"] == before["created"]
    assert rec["rekeyed"] == [f"{old.stem} -> {new.stem}: behaviour-neutral here"]


def test_rekey_refuses_an_entry_without_a_record(tmp_path):
    bare = tmp_path / "kind" / "0123456789abcdef.json"
    bare.parent.mkdir()
    bare.write_text('{"x": 1}')
    with pytest.raises(ConfigError, match="no 'cache' record"):
        runcache.rekey("kind", bare, {"a": 1}, "note", cache=tmp_path)
    assert bare.exists()


def test_cache_keys_follow_the_import_graph(tmp_path, monkeypatch):
    """The code fingerprint covers exactly the package modules a computation imports (also
    inside functions, also relative imports), computed from the source."""
    from glaudit import provenance

    pkg = tmp_path / "glaudit"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("import numpy\n\ndef f():\n    from . import b\n"
                                      "    from glaudit.c import thing\n")
    (pkg / "sub" / "b.py").write_text("X = 1\n")
    (pkg / "c.py").write_text("thing = 2\n")
    (pkg / "d.py").write_text("unrelated = 3\n")
    monkeypatch.setattr(provenance, "PACKAGE", pkg)
    assert provenance.imported_files("glaudit.sub.a") == (
        "__init__.py", "c.py", "sub/__init__.py", "sub/a.py", "sub/b.py")
    before = provenance.code_fingerprint("glaudit.sub.a")
    (pkg / "d.py").write_text("unrelated = 4\n")  # outside the closure: same key
    assert provenance.code_fingerprint("glaudit.sub.a") == before
    (pkg / "sub" / "b.py").write_text("import glaudit.d\nX = 1\n")  # a new import: new key
    assert "d.py" in provenance.imported_files("glaudit.sub.a")
    assert provenance.code_fingerprint("glaudit.sub.a") != before


def test_the_real_engines_import_what_they_compute_with():
    from glaudit import provenance

    diag = provenance.imported_files("glaudit.gap.diagnose")
    assert {"gap/diagnose.py", "gap/cells.py", "replay.py", "integrate.py"} <= set(diag)
    assert "cli.py" not in diag and "reproduce.py" not in diag and "claims.py" not in diag
    assert "calibrate.py" in provenance.imported_files("glaudit.gap.studies.calibration")
