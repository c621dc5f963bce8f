"""Env steps per second: raw gl-gym against the full residual + component stack, and PPO steps
per second with one and two workers, measured in one run.

    python benchmarks/step_overhead.py [--steps 2000] [--ppo-steps 4096]

The last line is ``wrapper overhead ratio: X.XX`` (raw steps/s divided by stack steps/s; the
issue's target is <= 1.15). Raw gl-gym is stepped with the same controls the rule controller
chose in the stack, so both integrate the same trajectory.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from glaudit import sim, train


def stack_rate(steps: int) -> tuple[float, list[np.ndarray]]:
    env = sim.make_audit_env(sim.EnvSpec("component_tomato", 120))
    env.reset(seed=0)
    controls = []
    zero = np.zeros(6)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, _, _, info = env.step(zero)
        controls.append(info["u_final"].astype(np.float32))
    return steps / (time.perf_counter() - t), controls


def raw_rate(controls: list[np.ndarray]) -> float:
    env = sim.make_env(120)
    env.reset(seed=0)
    t = time.perf_counter()
    for u in controls:
        env.step(u)
    return len(controls) / (time.perf_counter() - t)


def ppo_rate(steps: int, workers: int, tmp) -> float:
    base = train.RunSpec("component_tomato", 42, steps, start_days=(120,), season_days=10,
                         ppo=train.PPOSettings(n_steps=1024), checkpoint_every=steps)
    specs = [replace(base, seed=42 + i) for i in range(workers)]
    t = time.perf_counter()
    train.run_sweep(specs, tmp, n_jobs=workers)
    return workers * steps / (time.perf_counter() - t)


def main() -> None:
    import tempfile
    from pathlib import Path

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--ppo-steps", type=int, default=4096)
    a = ap.parse_args()
    stack, controls = stack_rate(a.steps)
    raw = raw_rate(controls)
    with tempfile.TemporaryDirectory() as d:
        p1 = ppo_rate(a.ppo_steps, 1, Path(d) / "1")
        p2 = ppo_rate(a.ppo_steps, 2, Path(d) / "2")
    print(f"raw gl-gym env.step: {raw:.0f} steps/s")
    print(f"residual + component stack: {stack:.0f} steps/s")
    print(f"PPO (incl. evaluation), 1 worker: {p1:.0f} steps/s; 2 workers: {p2:.0f} steps/s "
          f"(ratio {p2 / p1:.2f})")
    print(f"wrapper overhead ratio: {raw / stack:.2f}")


if __name__ == "__main__":
    main()
