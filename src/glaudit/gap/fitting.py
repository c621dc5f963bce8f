"""What the diagnosis's workers compute: replays of one window with effects at magnitudes
(cached per process), one effect's magnitude fitted on one half, and the simulations on the
family-wise test's magnitude grid. Every task takes the context and its :func:`fingerprint`,
so that a worker process serves repeated replays of the same window from memory."""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from glaudit import replay
from glaudit.data.contract import Context
from glaudit.gap import cells, nulltest
from glaudit.gap import effects as E
from glaudit.gap.settings import Settings

PENALTY = 1e3  # objective of a candidate whose replay failed (counted, never fatal)
#: Replays kept per worker process (about 60 kB each for a 3-day window): enough for a whole
#: diagnosis within noise, its continuous fits and the family-wise test's grid included.
RAW_CACHE_SIZE = 2048

_RAW: dict = {}


#: Precision of what :func:`fingerprint` and :func:`frame_hash` hash: the grounded inputs'
#: numbers to this many significant digits, the logged frames' numbers to this many decimals.
#: Some grounded inputs are derived by replays (the rail-pipe length that closes the logged
#: heating energy, found to about 1e-9 relative), and the hourly means of 5-min logs are sums
#: whose last bits follow the CPU's vector width; hashed in full, every machine would give other
#: keys, and a fresh clone would recompute every committed diagnosis.
FINGERPRINT_DIGITS = 6


def _rounded(obj):
    if isinstance(obj, float):
        return float(f"{obj:.{FINGERPRINT_DIGITS}g}")
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_rounded(v) for v in obj]
    return obj


def frame_hash(df: pd.DataFrame) -> int:
    """A hash of a logged frame with its float columns rounded to :data:`FINGERPRINT_DIGITS`
    decimals (see there)."""
    floats = df.select_dtypes("float").columns
    return int(pd.util.hash_pandas_object(df.assign(**{c: df[c].round(FINGERPRINT_DIGITS)
                                                       for c in floats}), index=False).sum())


def fingerprint(ctx: Context) -> str:
    """Hash of what a replay depends on (weather, actions and, when grounded, the grounded
    inputs: :mod:`glaudit.data.grounding`), to the precision :data:`FINGERPRINT_DIGITS`
    states, for per-process caching and cache keys."""
    h = hashlib.sha256()
    for f in (ctx.weather, ctx.actions):
        h.update(str(frame_hash(f)).encode())
    if "inputs" in ctx.meta:
        h.update(json.dumps(_rounded(ctx.meta["inputs"]), sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def split_effects(values: dict) -> tuple[dict, dict]:
    """``values`` (effect -> magnitude) split into model effects (integrated by the replay)
    and sensor effects (applied to its states)."""
    model = {k: v for k, v in values.items() if E.get(k).kind == "model"}
    return model, {k: v for k, v in values.items() if k not in model}


def evaluate(ctx: Context, fp: str, values: dict) -> replay.ReplayResult:
    """Replay with effects at magnitudes; model effects are integrated once per distinct set
    (cached in the process), sensor effects applied to that replay's states."""
    model, sensor = split_effects(values)
    key = (fp, tuple(sorted(model.items())))
    raw = _RAW.get(key)
    if raw is None:
        raw = replay.replay(ctx, scenario=E.scenario(model))
        if len(_RAW) >= RAW_CACHE_SIZE:
            _RAW.clear()
        _RAW[key] = raw
    if not sensor or not raw.ok:
        return raw
    return replay.observe(raw, ctx, E.scenario(sensor).observe)


def fit_one(ctx: Context, fp: str, fr: cells.Frame, name: str, fixed: dict, settings: Settings,
            half: str = "scoring") -> tuple[float, float, int, int]:
    """Fit one effect's magnitude on ``half`` (the scoring half, or the held-out one for the
    reverse fold of a tie) with ``fixed`` effects held: bounded scalar minimisation of J in the
    effect's 0..1 fitting coordinate, kept at the default when that is no worse. Returns the
    magnitude (effect units), its J, the number of replays and of failed replays."""
    e = E.get(name)
    fails = [0]

    def score(value: float) -> float:
        res = evaluate(ctx, fp, {**fixed, name: value})
        if not res.ok:
            fails[0] += 1
            return PENALTY
        j = cells.objective(fr, cells.simulated(res.hourly), half)["J"]
        return j if np.isfinite(j) else PENALTY

    r = minimize_scalar(lambda z: score(e.from_unit(z)), bounds=(0.0, 1.0), method="bounded",
                        options={"xatol": settings.fit_xatol})
    best, j_best = e.from_unit(r.x), float(r.fun)
    j0 = score(e.default)
    if j0 <= j_best:
        best, j_best = e.default, j0
    return float(best), j_best, int(r.nfev) + 1, fails[0]


def fit_task(ctx: Context, fp: str, new: str, selected: dict, settings: Settings,
             half: str = "scoring") -> dict:
    """Fit ``new`` on ``half`` with the ``selected`` effects held, then refit each selected one
    with the others held (one coordinate sweep). Returns the magnitudes and the simulated
    hourly channels."""
    fr = cells.frame(ctx, settings.block_hours)
    values = dict(selected)
    v, j, nfev, fails = fit_one(ctx, fp, fr, new, values, settings, half)
    values[new] = v
    for name in selected:
        others = {k: x for k, x in values.items() if k != name}
        v, j, n2, f2 = fit_one(ctx, fp, fr, name, others, settings, half)
        values[name] = v
        nfev, fails = nfev + n2, fails + f2
    res = evaluate(ctx, fp, values)
    return {"effect": new, "values": values, "scoring_J": j, "evaluations": nfev,
            "failures": fails, "ok": res.ok,
            "sim": cells.simulated(res.hourly) if res.ok else None}


def grid_task(ctx: Context, fp: str, name: str) -> list:
    """The simulation at each magnitude of :func:`glaudit.gap.nulltest.magnitude_grid` (None
    where the replay failed): what the within-noise family-wise test fits from."""
    out = []
    for value in nulltest.magnitude_grid(E.get(name)):
        res = evaluate(ctx, fp, {name: value})
        out.append(cells.simulated(res.hourly) if res.ok else None)
    return out
