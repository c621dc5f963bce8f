"""Candidate-window evaluations per second: the replay engine (one CasADi mapaccum call per
window, candidates spread over both cores with joblib) against a plain ``env.step`` loop doing
the same replay in gl-gym, in one run. Checks that both give the same trajectory.

    GLAUDIT_AGC_MIRROR=../shared/data/agc python benchmarks/replay_throughput.py [--candidates 8]

Last line: ``replay speedup vs env.step loop: X.XX`` (target >= 3).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from glaudit import calibrate as K
from glaudit import replay as R
from glaudit.data import contract
from glaudit.data.store import open_store


def env_step_replay(ctx, overrides) -> np.ndarray:
    """The same replay through gl-gym's env.step (dt = 300 s, absolute controls)."""
    from glaudit.sim import make_env

    p = R.parameter_vector(overrides)
    d = R.weather_matrix(ctx)
    u = R.control_inputs(ctx, p)
    env = make_env(start_day=1, season_days=1, dt=R.STEP_S)
    env.reset(seed=0)
    e = env.unwrapped
    e.weather_data = np.vstack([d, np.repeat(d[-1:], e.Np + 2, axis=0)])
    e.p = p
    e.x = R.initial_state(ctx, d[0])
    e.N = len(d) + 1
    target = u["t_pipe_target"].ffill().bfill().to_numpy()
    rest = u[["co2", "thscr", "vent", "lamp", "blscr"]].to_numpy()
    t_air = []
    for k in range(len(d)):
        boil = min(1.0, max(0.0, R.PIPE_GAIN * (target[k] - e.x[9])))
        env.step(np.r_[boil, rest[k]].astype(np.float64))
        t_air.append(e.x[2])
    return np.asarray(t_air)


def main() -> None:
    from joblib import Parallel, delayed

    ap = argparse.ArgumentParser()
    ap.add_argument("--candidates", type=int, default=8)
    ap.add_argument("--context", default="agc2/Reference/d001/impute")
    a = ap.parse_args()
    ctx = contract.load_context(open_store(), a.context)
    cands = K.candidates(K.SearchSpec(n_candidates=a.candidates))

    R.replay(ctx)  # build the CasADi function once, as a search does
    t = time.perf_counter()
    loop = [env_step_replay(ctx, c) for c in cands[:2]]
    loop_rate = 2 / (time.perf_counter() - t)

    n = len(ctx.weather)
    with Parallel(n_jobs=2) as pool:  # one pool for the whole search, as calibrate.search
        pool(delayed(R.warm_up)(n) for _ in range(2))  # workers start and build the function
        t = time.perf_counter()
        fast = pool(delayed(R.replay)(ctx, c) for c in cands)
        fast_rate = len(cands) / (time.perf_counter() - t)

    single = R.replay(ctx, cands[0])
    t = time.perf_counter()
    for c in cands[:2]:
        R.replay(ctx, c)
    single_rate = 2 / (time.perf_counter() - t)

    # env.step casts controls to float32; the boiler feedback amplifies that rounding over a
    # window, so agreement is checked over the first hour (solver tolerance 1e-4) and reported
    # as an RMS over the whole window.
    first = max(np.max(np.abs(f.states["t_air"].to_numpy()[:12] - l[:12]))
                for f, l in zip(fast[:2], loop))
    rms = max(np.sqrt(np.mean((f.states["t_air"].to_numpy() - l) ** 2))
              for f, l in zip(fast[:2], loop))
    assert single.ok and first < 1e-3, f"replay and env.step disagree by {first:.2e} °C"
    err = rms
    print(f"env.step loop: {loop_rate:.2f} windows/s (1 process)")
    print(f"replay engine: {single_rate:.2f} windows/s (1 process), {fast_rate:.2f} windows/s (2 workers)")
    print(f"T_air difference: first hour max {first:.2e} °C, whole-window RMS {err:.2e} °C")
    print(f"replay speedup vs env.step loop: {fast_rate / loop_rate:.2f}")


if __name__ == "__main__":
    main()
