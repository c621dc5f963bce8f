"""Outputs can never destroy inputs: ``--force`` replaces only what a glaudit command made;
the mirror, the caches, the repository and the inputs are never a target; two commands on one
output are kept apart; every refused command writes nothing anywhere."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from glaudit import paths, safeio
from glaudit.cli import main
from glaudit.errors import ConfigError
from conftest import tree_digest

CID = "agc4/Trigger/d001/impute"


@pytest.fixture
def fake_mirror(tmp_path, monkeypatch):
    """A folder standing for the user's mirror (named by $GLAUDIT_AGC_MIRROR) and a cache."""
    m = tmp_path / "mirror"
    (m / "agc2" / "Reference").mkdir(parents=True)
    (m / "agc2" / "Reference" / "GreenhouseClimate.csv").write_text("raw bytes\n")
    (m / "SOURCES.md").write_text("provenance\n")
    cache = tmp_path / "cache"
    (cache / "contexts").mkdir(parents=True)
    (cache / "contexts" / "entry.json").write_text("{}")
    monkeypatch.setenv("GLAUDIT_AGC_MIRROR", str(m))
    monkeypatch.setenv("GLAUDIT_CACHE", str(cache))
    return m, cache


def _digests(*roots):
    return [tree_digest(r) for r in roots]


def test_force_never_replaces_the_mirror_its_folders_or_the_cache(mirror, fake_mirror, tmp_path,
                                                                   capsys):
    m, cache = fake_mirror
    before = _digests(m, cache)
    for target in (m, m / "agc2", m / "agc2" / "Reference", cache, cache / "contexts",
                   tmp_path, m / "agc2" / "new"):
        code = main(["export-context", "--source", str(mirror), CID, str(target), "--force"])
        err = capsys.readouterr().err
        assert code == 2, (target, err)
        assert "never" in err and "Traceback" not in err, err
    assert _digests(m, cache) == before
    # the real mirror named by --source is protected as well
    code = main(["export-context", "--source", str(mirror), CID, str(mirror / "agc4"),
                 "--force"])
    assert code == 2 and "--source mirror" in capsys.readouterr().err


def test_force_replaces_only_a_folder_a_glaudit_command_made(mirror, tmp_path, capsys):
    mine = tmp_path / "copy_of_my_data"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    assert main(["export-context", "--source", str(mirror), CID, str(mine), "--force"]) == 2
    assert "not made by glaudit" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "mine"
    ours = tmp_path / "ours"
    assert main(["export-context", "--source", str(mirror), CID, str(ours)]) == 0
    marker = json.loads((ours / safeio.MARKER).read_text())
    assert marker["made_by"] == "glaudit" and marker["command"].startswith("glaudit export")
    assert main(["export-context", "--source", str(mirror), CID, str(ours), "--force"]) == 0
    # a forged marker is not a marker
    (mine / safeio.MARKER).write_text("not json")
    assert main(["export-context", "--source", str(mirror), CID, str(mine), "--force"]) == 2


def test_repository_folders_are_never_targets(mirror, capsys):
    for target in (paths.ROOT, paths.ROOT / "tables", paths.ROOT / "src" / "glaudit" / "x",
                   paths.ROOT / ".git" / "x", paths.ROOT.parent):
        before = sorted(p.name for p in target.parent.iterdir())
        assert main(["export-context", "--source", str(mirror), CID, str(target),
                     "--force"]) == 2, target
        err = capsys.readouterr().err
        assert "choose another output" in err, err
        assert sorted(p.name for p in target.parent.iterdir()) == before


def test_an_output_inside_its_input_or_holding_it_is_refused(mirror, tmp_path, capsys):
    data = tmp_path / "logs"
    assert main(["export-context", "--source", str(mirror), CID, str(data)]) == 0
    before = tree_digest(data)
    for out in (data, data / "sub", tmp_path):
        assert main(["diagnose", "--data", str(data), "--out", str(out), "--force"]) == 2
        err = capsys.readouterr().err
        assert "input" in err and "Traceback" not in err, err
    assert tree_digest(data) == before and not (data / "sub").exists()


def test_a_second_writer_of_one_output_is_refused_naming_the_first(mirror, tmp_path, capsys):
    out = tmp_path / "diag"
    with safeio.output_directory(out) as tmp:
        (tmp / "half.txt").write_text("the first command is still writing")
        code = main(["export-context", "--source", str(mirror), CID, str(out)])
        err = capsys.readouterr().err
        assert code == 2 and "being written by another glaudit command" in err
        assert f"pid {os.getpid()}" in err
    assert (out / "half.txt").is_file()  # the first one finished as if alone
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # lock removed


def test_the_lock_is_released_when_its_holder_dies(tmp_path):
    out = tmp_path / "out"
    code = ("import os, sys; from glaudit import safeio\n"
            f"with safeio.output_directory({str(out)!r}) as t:\n"
            "    os._exit(0)\n")  # no cleanup at all: the kernel drops the lock with the process
    subprocess.run([sys.executable, "-c", code], check=True)
    with safeio.output_directory(out) as tmp:
        (tmp / "x").write_text("y")
    assert (out / "x").read_text() == "y"


def test_sigterm_exits_143_leaving_nothing(mirror, tmp_path, monkeypatch, capsys):
    from glaudit.data import contract as K

    def terminated(ctx, directory):
        (directory / "weather.csv").write_text("partial")
        os.kill(os.getpid(), signal.SIGTERM)
    monkeypatch.setattr(K, "write_context_dir", terminated)
    out = tmp_path / "ctx"
    assert main(["export-context", "--source", str(mirror), CID, str(out)]) == 143
    assert capsys.readouterr().err.strip() == "glaudit: terminated (SIGTERM)"
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored


def test_score_force_replaces_only_a_scored_trace(tmp_path, capsys):
    trace = tmp_path / "trace.csv"
    trace.write_text("t_air,rh_air,co2_air,radiation,t_out,boil,co2,thscr,vent,lamp,blscr\n"
                     "21,75,600,300,12,0.2,0.5,0,0.1,0,0\n" * 1)
    other = tmp_path / "my_other_log.csv"
    other.write_text("precious\n")
    assert main(["score", str(trace), "--crop", "tomato", "--out", str(other), "--force"]) == 2
    assert "not written by glaudit" in capsys.readouterr().err
    assert other.read_text() == "precious\n"
    out = tmp_path / "scored.csv"
    assert main(["score", str(trace), "--crop", "tomato", "--out", str(out)]) == 0
    assert main(["score", str(trace), "--crop", "tomato", "--out", str(out), "--force"]) == 0


# ------------------------------------------------------------------- exit codes of user errors
def _user_error(args, capsys, *named):
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "internal error" not in err and "Traceback" not in err
    for n in named:
        assert n in err, (n, err)


def test_claims_on_a_missing_or_empty_folder_or_unknown_notebook(tmp_path, capsys):
    _user_error(["claims", "--tables", str(tmp_path / "nope")], capsys, "no such folder")
    _user_error(["claims", "--tables", str(tmp_path)], capsys, "no tables")
    _user_error(["claims", "--notebook", "99_nothing"], capsys, "99_nothing", "08_agc_scoring")


def test_bad_numbers_and_repeated_names_are_user_errors(tmp_path, capsys):
    out = str(tmp_path / "t")
    _user_error(["twin", "--context", CID, "--seed", "-1", "--out", out], capsys, "--seed")
    _user_error(["diagnose", "--context", CID, "--seed", "x", "--out", out], capsys, "--seed")
    _user_error(["diagnose", "--context", CID, "--n-jobs", "0", "--out", out], capsys,
                "--n-jobs")
    _user_error(["twin", "--context", CID, "--effect", "leakage=1e-4", "--effect",
                 "leakage=3e-4", "--out", out], capsys, "leakage", "more than once")
    _user_error(["contexts", "--sources", "agc2", "agc2"], capsys, "agc2", "more than once")
    assert not (tmp_path / "t").exists()


def test_a_cache_variable_naming_a_file_is_a_user_error(tmp_path, monkeypatch, capsys):
    f = tmp_path / "cachefile"
    f.write_text("x")
    monkeypatch.delenv("GLAUDIT_AGC_MIRROR", raising=False)
    monkeypatch.setenv("GLAUDIT_CACHE", str(f))
    _user_error(["contexts"], capsys, "GLAUDIT_CACHE", "not a directory")
    assert f.read_text() == "x"
    with pytest.raises(ConfigError):
        paths.cache_dir()


def test_a_truncated_listing_cache_is_reported_and_rebuilt(mirror, tmp_path, monkeypatch,
                                                           capsys, caplog):
    monkeypatch.setenv("GLAUDIT_CACHE", str(tmp_path / "cache"))
    assert main(["contexts", "--source", str(mirror), "--sources", "agc4"]) == 0
    first = capsys.readouterr().out
    [entry] = (tmp_path / "cache" / "contexts").glob("*.json")
    entry.write_text(entry.read_text()[:100])
    assert main(["contexts", "--source", str(mirror), "--sources", "agc4"]) == 0
    assert capsys.readouterr().out == first
    assert entry.name in caplog.text and "rebuilding" in caplog.text
    json.loads(entry.read_text())  # rebuilt whole


def test_refusals_leave_no_cache_entry_build_folder_or_scratch(tmp_path, monkeypatch, capsys):
    import tempfile

    monkeypatch.setenv("GLAUDIT_CACHE", str(tmp_path / "cache"))
    empty = tmp_path / "empty_mirror"
    empty.mkdir()
    _user_error(["contexts", "--source", str(empty)], capsys, "no context qualifies")
    assert not (tmp_path / "cache" / "contexts").exists() or \
        not list((tmp_path / "cache" / "contexts").iterdir())
    build = paths.BUILD / "smoke" / "notebooks"
    existed = build.exists()
    scratch_before = set(Path(tempfile.gettempdir()).glob("glaudit-check-*"))
    _user_error(["reproduce", "--profile", "smoke", "--only", "99_nothing"], capsys,
                "unknown notebook")
    _user_error(["reproduce", "--profile", "paper", "--check", "--only", "99_nothing"], capsys,
                "unknown notebook")
    assert build.exists() == existed
    assert set(Path(tempfile.gettempdir()).glob("glaudit-check-*")) == scratch_before


# ------------------------------------------------------------ found by a second user round
def test_the_repository_takes_no_output_but_build_and_the_report(mirror, tmp_path, capsys,
                                                                monkeypatch):
    docs = tree_digest(paths.ROOT / "docs")
    for target in (paths.ROOT / "docs", paths.ROOT / "new_untracked_folder"):
        assert main(["export-context", "--source", str(mirror), CID, str(target),
                     "--force"]) == 2
        assert "repository" in capsys.readouterr().err
    assert tree_digest(paths.ROOT / "docs") == docs
    assert not (paths.ROOT / "new_untracked_folder").exists()
    mine = tmp_path / "mine"
    assert main(["export-context", "--source", str(mirror), CID, str(mine)]) == 0
    monkeypatch.chdir(mine)
    assert main(["export-context", "--source", str(mirror), CID, ".", "--force"]) == 2
    assert "current folder" in capsys.readouterr().err
    assert (mine / "weather.csv").is_file()


def test_unwritable_places_and_cache_variables_are_user_errors(mirror, tmp_path, monkeypatch,
                                                               capsys):
    _user_error(["export-context", "--source", str(mirror), CID, "/proc/glaudit_out"], capsys,
                "cannot write output")
    monkeypatch.setenv("GLAUDIT_CACHE", "/proc/glaudit_cache")
    monkeypatch.delenv("GLAUDIT_AGC_MIRROR", raising=False)
    _user_error(["contexts"], capsys, "download cache")
    monkeypatch.setenv("GLAUDIT_CACHE", str(tmp_path / "cache"))
    f = tmp_path / "runsfile"
    f.write_text("x")
    monkeypatch.setenv("GLAUDIT_RUNS", str(f))
    _user_error(["export-context", "--source", str(mirror), CID, str(tmp_path / "o")], capsys,
                "GLAUDIT_RUNS")
    assert not (tmp_path / "o").exists()


def test_claims_refuse_tables_they_cannot_read(tmp_path, capsys):
    import shutil

    _user_error(["claims", "--notebook", ""], capsys, "no claims registered")
    ctx = tmp_path / "ctx"
    ctx.mkdir()
    (ctx / "weather.csv").write_text("time,t_out\n")
    _user_error(["claims", "--tables", str(ctx)], capsys, "holds none of the")
    for name, body in (("tab_500k.csv", os.urandom(2000)), ("tab_500k.csv", None),
                       ("tab_500k.csv", b"")):
        t = tmp_path / "t"
        shutil.rmtree(t, ignore_errors=True)
        shutil.copytree(paths.TABLES, t)
        if body is None:  # truncated mid-line
            text = (t / name).read_bytes()
            (t / name).write_bytes(text[:len(text) // 2 + 3])
        else:
            (t / name).write_bytes(body)
        code = main(["claims", "--tables", str(t)])
        err = capsys.readouterr().err
        assert code == 2 and "tab_500k.csv" in err and "internal error" not in err, err


def test_a_cache_that_cannot_be_written_is_named(mirror, tmp_path, monkeypatch, capsys, caplog):
    monkeypatch.setenv("GLAUDIT_CACHE", "/proc/glaudit_cache")
    assert main(["contexts", "--source", str(mirror), "--sources", "agc4"]) == 0  # uncached
    assert "answering without the cache" in caplog.text
    capsys.readouterr()
    data = tmp_path / "logs"
    monkeypatch.setenv("GLAUDIT_CACHE", str(tmp_path / "cache"))
    assert main(["export-context", "--source", str(mirror), CID, str(data)]) == 0
    monkeypatch.setenv("GLAUDIT_CACHE", "/proc/glaudit_cache")
    from glaudit import integrate, replay

    def forget():  # the built integrators hold the compiled library: build anew
        for f in (integrate.cvodes, replay._window_function, replay._batch_function,
                  replay._step_function):
            f.cache_clear()
    forget()
    _user_error(["diagnose", "--data", str(data), "--effects", "leakage", "--n-jobs", "1",
                 "--out", str(tmp_path / "d")], capsys, "compiled GreenLight model",
                "GLAUDIT_CACHE")
    assert not (tmp_path / "d").exists()
    forget()
