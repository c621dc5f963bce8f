"""Tiny real PPO runs: cache, resume after interruption, determinism, the executors."""
import json
from dataclasses import replace

import pandas as pd
import pytest

from glaudit import train as T

TINY = T.RunSpec("component_tomato", seed=42, total_steps=256, start_days=(120, 180),
                 season_days=1, ppo=T.PPOSettings(n_steps=64, batch_size=64, n_epochs=1),
                 checkpoint_every=128)


def test_run_writes_cache_and_reuses_it(tmp_path):
    r = T.train(TINY, tmp_path)
    run = tmp_path / TINY.key()
    assert {"spec.json", "model.zip", "vecnormalize.pkl", "curve.csv", "trace.csv.gz",
            "result.json"} <= {p.name for p in run.iterdir()}
    assert json.loads((run / "spec.json").read_text())["seed"] == 42
    record = json.loads((run / "provenance.json").read_text())  # the run cache's record
    assert record["config"]["key"] == TINY.key() and record["config"]["seed"] == 42
    assert {"commit", "versions", "command", "created"} <= set(record)
    trace = T.load_trace(TINY, tmp_path)
    assert set(trace["start_day"]) == {120, 180} and len(trace) == 2 * 97  # gl-gym runs N + 1 steps
    assert {"time", "u_rule_co2", "u_res_co2", "co2", "native_reward", "temperature_comfort"} <= set(trace)
    for day, g in trace.groupby("start_day"):
        t = pd.to_datetime(g["time"])
        assert t.iloc[0] == pd.Timestamp(2010, 1, 1) + pd.Timedelta(days=day, minutes=15)
        assert (t.diff().dropna() == pd.Timedelta("15min")).all()
    assert (trace["u_res_boil"].abs() <= 0.15 + 1e-9).all()
    assert r["native_return"] == pytest.approx(trace.groupby("start_day").native_reward.sum().mean())
    (run / "trace.csv.gz").write_bytes(b"")  # a reused run must not retrain: result is read
    assert T.train(TINY, tmp_path) == r
    (run / "trace.csv.gz").unlink()  # a committed cache has no traces: they are re-evaluated
    assert T.train(TINY, tmp_path) == r
    pd.testing.assert_frame_equal(T.load_trace(TINY, tmp_path), trace)


def test_same_seed_gives_identical_evaluation_trace(tmp_path):
    T.train(TINY, tmp_path / "a")
    T.train(TINY, tmp_path / "b")
    pd.testing.assert_frame_equal(T.load_trace(TINY, tmp_path / "a"), T.load_trace(TINY, tmp_path / "b"))


def test_interrupted_run_resumes_from_checkpoint(tmp_path, monkeypatch):
    import stable_baselines3 as sb3

    real_learn = sb3.PPO.learn
    calls = []

    def learn(self, *a, **k):
        if len(calls) == 1 and not resumed:
            raise KeyboardInterrupt("simulated interruption in the second chunk")
        out = real_learn(self, *a, **k)
        calls.append(self.num_timesteps)
        return out
    resumed = False
    monkeypatch.setattr(sb3.PPO, "learn", learn)
    with pytest.raises(KeyboardInterrupt):
        T.train(TINY, tmp_path)
    run = tmp_path / TINY.key()
    assert calls == [128] and (run / "checkpoint.zip").is_file()
    assert not (run / "result.json").exists()
    assert T.run_state(TINY, tmp_path) == "checkpoint at 128 steps"
    resumed = True
    calls.clear()
    r = T.train(TINY, tmp_path)
    assert calls == [256]  # only the missing chunk was trained
    assert (run / "result.json").is_file() and not (run / "checkpoint.zip").exists()
    assert r["total_steps"] == 256


def test_spec_hash_covers_every_field():
    assert TINY.key() != replace(TINY, seed=123).key()
    assert TINY.key() != replace(TINY, weights=(("screen", 0.0),)).key()
    assert TINY.key() == replace(TINY, checkpoint_every=999).key()
    assert TINY.name == "component_tomato_s42_0k"


def test_rule_floor_is_zero_residual(tmp_path):
    f = T.evaluate_rule_floor(TINY)
    assert (f["u_res_boil"] == 0).all() and (f["boil"] == f["u_rule_boil"]).all()


def test_sweep_with_joblib_processes_and_cache(tmp_path):
    specs = [TINY, replace(TINY, seed=123)]
    out = T.run_sweep(specs, tmp_path, n_jobs=2)
    assert [o["seed"] for o in out] == [42, 123]
    assert T.run_sweep(specs, tmp_path, n_jobs=1) == out  # from the cache


@pytest.mark.slow
def test_sweep_on_a_local_two_worker_dask_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = T.run_sweep([TINY, replace(TINY, seed=456)], tmp_path,
                          scheduler=cluster.scheduler_address)
    assert sorted(o["seed"] for o in out) == [42, 456]
    assert all((tmp_path / T.RunSpec.key(s) / "result.json").is_file()
               for s in [TINY, replace(TINY, seed=456)])


def test_default_simulator_keys_unchanged_by_the_params_field():
    """Adding the calibrated-simulator field must not orphan existing default-simulator runs:
    a spec without overrides hashes as it did before the field existed (the pinned key)."""
    calibrated = replace(TINY, params=((46, 15.0),))
    assert calibrated.key() != TINY.key()
    assert T.RunSpec("scalar_tomato", 42, 500_000, start_days=(120, 180, 240), season_days=60,
                     ppo=T.PPOSettings()).key() == "1034b429119f64c0"


def test_curve_sums_episodes_across_learn_chunks(tmp_path):
    """TINY's 97-step episodes (2 envs in lockstep: 194 timesteps) straddle the chunk boundary
    at 128; each must still be recorded whole."""
    assert T.chunk_boundaries(TINY) == [128, 256]
    T.train(TINY, tmp_path)
    c = T.load_curve(TINY, tmp_path)
    assert len(c) == 2 and (c["episode_steps"] == T.episode_length(TINY)).all()
    assert c["complete"].all() and list(c["start_day"]) == [120, 180]
    # a curve written before the fix has no episode_steps: the straddling episode is flagged
    path = tmp_path / TINY.key() / "curve.csv"
    pd.read_csv(path).drop(columns="episode_steps").to_csv(path, index=False)
    assert not T.load_curve(TINY, tmp_path)["complete"].any()


def test_chunk_boundaries_follow_whole_rollouts():
    spec = replace(TINY, total_steps=500_000, checkpoint_every=50_000,
                   start_days=(120, 180, 240), ppo=T.PPOSettings())
    b = T.chunk_boundaries(spec)
    assert b[:2] == [55_296, 110_592] and b[-1] == 503_808  # rollouts of 2048 x 3 steps
    assert all(x % 6144 == 0 for x in b)


def test_learning_curves_average_per_seed_then_over_seeds(tmp_path):
    from glaudit import audit

    specs = {"component_tomato": [TINY, replace(TINY, seed=123)]}
    for s in specs["component_tomato"]:
        T.train(s, tmp_path)
    lc = audit.learning_curves(specs, tmp_path, bin_steps=256)
    assert list(lc["start_day"]) == [120, 180] and (lc["n_seeds"] == 2).all()
    per_seed = [T.load_curve(s, tmp_path).set_index("start_day")["native_return"]
                for s in specs["component_tomato"]]
    assert lc.set_index("start_day")["mean"].to_dict() == pytest.approx(
        ((per_seed[0] + per_seed[1]) / 2).to_dict())


def test_longer_run_continues_the_finished_shorter_run(tmp_path, monkeypatch):
    import stable_baselines3 as sb3

    assert T.run_state(TINY, tmp_path) == "not started"
    T.train(TINY, tmp_path)
    assert T.run_state(TINY, tmp_path) == "done"
    longer = replace(TINY, total_steps=512)
    assert T.shorter_finished_run(longer, tmp_path) == tmp_path / TINY.key()
    assert T.shorter_finished_run(replace(longer, seed=7), tmp_path) is None
    assert T.shorter_finished_run(TINY, tmp_path) is None
    real_learn, calls = sb3.PPO.learn, []

    def learn(self, *a, **k):
        calls.append(self.num_timesteps)
        return real_learn(self, *a, **k)
    monkeypatch.setattr(sb3.PPO, "learn", learn)
    r = T.train(longer, tmp_path)
    assert calls == [256, 384]  # only the steps beyond the shorter run are trained
    assert r["continued_from"] == TINY.key() and r["total_steps"] == 512
    curve = T.load_curve(longer, tmp_path)
    assert curve["timesteps"].iloc[0] == T.load_curve(TINY, tmp_path)["timesteps"].iloc[0]


def test_sweep_orders_a_continuation_after_the_run_it_continues(tmp_path):
    """Listed first, the longer run still starts after (and waits for) the shorter one, so it
    continues it rather than training its first 256 steps again."""
    longer = replace(TINY, total_steps=512)
    other = replace(TINY, seed=7)
    order = T.continuation_order([longer, other, TINY])
    assert [(s.key(), a) for s, a in order] == [(other.key(), None), (TINY.key(), None),
                                                (longer.key(), TINY.key())]
    out = T.run_sweep([longer, TINY], tmp_path, n_jobs=2)
    assert [o["total_steps"] for o in out] == [512, 256]  # in the order asked for
    cont = json.loads((tmp_path / longer.key() / "continued_from.json").read_text())
    assert cont == {"key": TINY.key()}


def test_a_continuation_whose_run_never_finishes_fails_clearly(tmp_path):
    with pytest.raises(RuntimeError, match="waited .* for the run it continues"):
        T._train_one(replace(TINY, total_steps=512), str(tmp_path), after=TINY.key(),
                     poll_s=0.01, max_wait_s=0.02)
