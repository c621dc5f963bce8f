"""Synthetic logs with known, withheld effects: the proof that the diagnosis finds what it says.

A twin keeps a real context's weather and logged actions, replays them through GreenLight with
the given effects at the given magnitudes, and records the simulated climate as the indoor log,
with measurement noise from :mod:`glaudit.gap.noise` (seeded). Hours missing in the real log
stay missing; the first complete hour keeps the real log's values, because a replay takes its
initial state from it (so the twin's replay starts where the replay that made it started). It is written as a contract directory that :func:`glaudit.data.contract.
read_context_dir` (and so ``glaudit diagnose --data``) reads like any other; the truth goes to
``twin.json`` beside it, which the diagnosis never reads.
"""
from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit import replay as R
from glaudit.data.contract import Context, write_context_dir
from glaudit.errors import ConfigError
from glaudit.gap import effects as E
from glaudit.gap.cells import J_CHANNELS
from glaudit.gap.noise import PHI, ar1, twin_noise_sd
from glaudit.gap.window import SolverError

NOISE_CHOICES = ("default", "none")
CLIP = {"t_air": (-np.inf, np.inf), "rh_air": (0.0, 100.0), "co2_air": (0.0, np.inf)}


def make_twin(ctx: Context, effects: dict | None = None, *, noise: str = "default",
              seed: int = 0, log_change: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
              log_change_note: str = "", source: np.ndarray | None = None,
              source_note: str = "") -> tuple[Context, dict]:
    """The twin of ``ctx`` and its truth record. ``log_change`` alters the simulated log
    before noise is added (an effect outside the library, for the benchmark); ``source`` is an
    (N, 3) extra source in the air's balances on the 5-min weather grid
    (:attr:`glaudit.replay.Scenario.sources`: a physical term outside the library, for the
    discovery benchmark), described by ``source_note``."""
    if noise not in NOISE_CHOICES:
        raise ConfigError(f"--noise {noise!r}: choose one of {list(NOISE_CHOICES)}")
    values = {E.get(k).name: E.get(k).check(v) for k, v in (effects or {}).items()}
    scenario = E.scenario(values)
    if source is not None:
        scenario.sources = [lambda d, s=np.asarray(source, float): s]
    res = R.replay(ctx, scenario=scenario)
    if not res.ok:
        raise SolverError(f"{ctx.id}: replay with effects {values} failed ({res.error})")
    indoor = ctx.indoor.copy()
    for c in J_CHANNELS:
        sim = res.hourly[c].to_numpy(float)
        indoor[c] = np.where(indoor[c].notna().to_numpy(), sim, np.nan)
    if log_change is not None:
        indoor = log_change(indoor)
    sd = twin_noise_sd(ctx.indoor)
    rng = np.random.default_rng(seed)
    if noise == "default":
        for c in J_CHANNELS:
            indoor[c] = np.clip(indoor[c].to_numpy(float) + ar1(len(indoor), sd[c], rng), *CLIP[c])
    # the replay starts from the log's first complete row: keep the source's, so that a replay
    # of the twin starts where the replay that made it started
    first = ctx.indoor.dropna(subset=list(J_CHANNELS)).index[0]
    indoor.loc[first, list(J_CHANNELS)] = ctx.indoor.loc[first, list(J_CHANNELS)]
    truth = {"source_context": ctx.id, "effects": values, "noise": noise,
             "noise_sd": sd if noise == "default" else {c: 0.0 for c in J_CHANNELS},
             "noise_phi_per_hour": PHI, "seed": seed, "log_change": log_change_note or None}
    if source is not None:
        truth["source"] = source_note or "an extra source term"
    meta = {**ctx.meta, "id": f"twin/{ctx.id}", "twin_of": ctx.id}
    return Context(meta["id"], ctx.crop, ctx.weather.copy(), ctx.actions.copy(), indoor,
                   meta), truth


def write_twin(twin: Context, truth: dict, directory: str | Path) -> Path:
    """Write the twin's contract files and ``twin.json`` into ``directory`` (which the caller
    makes safe: see :func:`glaudit.safeio.output_directory`)."""
    d = write_context_dir(twin, directory)
    (d / "twin.json").write_text(json.dumps(truth, indent=1) + "\n")
    return d
