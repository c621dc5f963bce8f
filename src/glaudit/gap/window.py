"""One window ready to diagnose: its hourly frame (log, halves, regimes, blocks), the default
simulation, the measurement noise, the held-out bootstrap and the gap before any effect.
Prepared once; every stage of :mod:`glaudit.gap.diagnose` reads it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from glaudit import replay
from glaudit.data.contract import Context
from glaudit.errors import DataError, GlauditError
from glaudit.gap import cells
from glaudit.gap.fitting import evaluate, fingerprint
from glaudit.gap.noise import estimate_noise_sd, noise_j
from glaudit.gap.settings import Settings


class SolverError(GlauditError):
    """The replay of the context itself failed; nothing can be diagnosed."""


@dataclass
class HalfView:
    """The half on which candidates are ranked and selected (``Settings.select_on``): its name
    (:data:`glaudit.gap.cells.HALVES`), bootstrap blocks and weights, and the default
    simulation's per-block (sse, count) and J there."""

    name: str
    blocks: np.ndarray
    weights: np.ndarray
    base_sse: tuple
    j_before: float


@dataclass
class Window:
    """A context prepared for diagnosis (see :func:`prepare`)."""

    ctx: Context
    frame: cells.Frame
    fp: str                         # :func:`glaudit.gap.fitting.fingerprint` of the context
    base: replay.ReplayResult       # the replay with default GreenLight
    sim0: dict                      # its hourly channels
    noise: dict                     # measurement-noise sd per channel (°C, %, ppm)
    j_noise: float                  # J of that noise alone
    heldout_blocks: np.ndarray      # the held-out half's bootstrap blocks
    weights: np.ndarray             # block-bootstrap weights over them (n_boot × blocks)
    base_sse: tuple                 # held-out per-block (sse, count) of the default simulation
    j_before: float                 # held-out J of the default simulation
    gap_exceeds_noise: bool         # j_before > none_factor × j_noise
    sel: HalfView | None = None     # the selection half, when it is not the held-out one

    @property
    def selection(self) -> HalfView:
        """Where candidates are ranked and selected: the scoring half (``select_on``
        ``scoring``) or the held-out one."""
        if self.sel is not None:
            return self.sel
        return HalfView("heldout", self.heldout_blocks, self.weights, self.base_sse,
                        self.j_before)


def check_splittable(ctx: Context, fr: cells.Frame, settings: Settings, source=None) -> None:
    """A window too short to split into scoring and held-out halves is refused."""
    for half in ("scoring", "heldout"):
        rows = fr.rows(half)
        for c in cells.J_CHANNELS:
            n = int((rows & fr.valid[c]).sum())
            if n < settings.min_half_hours:
                raise DataError(source or ctx.id,
                                f"window too short to split: the {half} half has {n} valid "
                                f"hourly rows of {c} (at least {settings.min_half_hours} needed "
                                f"per half; split at {ctx.split_time})", column=c)
        if len(np.unique(fr.block[rows])) < 2:
            raise DataError(source or ctx.id, f"window too short to split: the {half} half spans "
                            f"fewer than two {settings.block_hours}-hour bootstrap blocks")


def prepare(ctx: Context, settings: Settings, source=None) -> Window:
    """Frame the context, replay it with default GreenLight and measure the gap before any
    effect. ``source`` names the input in errors (default: the context id)."""
    fr = cells.frame(ctx, settings.block_hours)
    check_splittable(ctx, fr, settings, source)
    fp = fingerprint(ctx)
    base = evaluate(ctx, fp, {})
    if not base.ok:
        raise SolverError(f"{source or ctx.id}: the replay with default GreenLight failed "
                          f"({base.error}); nothing to diagnose")
    sim0 = cells.simulated(base.hourly)
    noise = estimate_noise_sd(fr.obs, fr.valid, sim0)
    j_noise = noise_j(noise)
    blocks = np.unique(fr.block[fr.heldout])
    weights = cells.bootstrap_weights(len(blocks), settings.n_boot, settings.seed + 1)
    j_before = cells.objective(fr, sim0, "heldout")["J"]
    sel = None
    if settings.select_on == "scoring":
        sblocks = np.unique(fr.block[fr.scoring])
        sel = HalfView("scoring", sblocks,
                       cells.bootstrap_weights(len(sblocks), settings.n_boot, settings.seed + 4),
                       cells.block_sse(fr, sim0, fr.scoring),
                       cells.objective(fr, sim0, "scoring")["J"])
    return Window(ctx, fr, fp, base, sim0, noise, j_noise, blocks, weights,
                  cells.block_sse(fr, sim0, fr.heldout), j_before,
                  bool(j_before > settings.none_factor * j_noise), sel)


def input_tracking(ctx: Context, res: replay.ReplayResult) -> list[dict]:
    """How well the replay reproduces the logged inputs that drive it (hourly, valid rows)."""
    out = []
    h, a = res.hourly, ctx.actions
    valid = a["valid"].to_numpy(bool) if "valid" in a else np.ones(len(a), bool)

    def row(name, units, sim, log, note):
        m = valid & np.isfinite(sim) & np.isfinite(log)
        if not m.any():
            return
        r = sim[m] - log[m]
        out.append({"input": name, "units": units, "n": int(m.sum()), "bias": float(r.mean()),
                    "rmse": float(np.sqrt((r ** 2).mean())), "note": note})

    rail = replay.pipe_columns(ctx)[0]  # the logged pipe the replay prescribed
    if rail in a and a[rail].notna().any():
        row("t_pipe", "°C", h["t_pipe"].to_numpy(float), a[rail].to_numpy(float),
            f"replayed pipe temperature (the logged {rail}, prescribed: hourly means of "
            "end-of-step states) vs logged")
    if res.meta.get("boiler_mode", "").startswith("off"):
        out.append({"input": "heating", "units": "-", "n": 0, "bias": None, "rmse": None,
                    "note": "no pipe temperature or heating setpoint logged: the replayed "
                            "boiler stays off, so cold-hour residuals may be a missing input"})
    if "co2_dos" in a and a["co2_dos"].notna().any():
        cap = res.meta.get("co2_capacity_kg_m2_h", np.nan)
        row("co2_dos", "kg m-2 h-1", h["u_co2"].to_numpy(float) * cap,
            a["co2_dos"].to_numpy(float), "delivered CO2 dose (valve x capacity) vs logged")
    return out + energy_closure(ctx, res)


#: Energy closure: a window whose replayed daily energy is off the logged one by more than this
#: (relative, over the window's logged days) has an input problem, not a model effect.
CLOSURE_LIMIT = 0.15
CLOSURE = {"lamp_electricity": ("lamp_kWh_m2", "kWh m-2 d-1"),
           "heating_energy": ("heat_MJ_m2", "MJ m-2 d-1")}


def replayed_daily_energy(ctx: Context, res: replay.ReplayResult) -> pd.DataFrame:
    """The energy the replay puts in per local day: lamp electricity (kWh m-2: hourly lamp
    fraction × the replay's lamp power) and heating (MJ m-2: boiler heat into the rail pipe,
    uBoil × pBoil / aFlr, plus the grow pipes' heat under grounded inputs)."""
    step_s = replay.STEP_S
    st = res.states.set_index(res.states["time"] - pd.Timedelta(seconds=step_s))
    heat_w = st["u_boil"] * res.meta["boiler_W_m2"] + st["q_grow"]
    heat = (heat_w * step_s / 1e6).groupby(st.index.tz_localize(None).normalize()).sum()
    lamp = ctx.actions.set_index("time")["lamp"] if "lamp" in ctx.actions else None
    out = pd.DataFrame({"heat_MJ_m2": heat})
    if lamp is not None:
        kwh = (lamp.fillna(0.0).clip(0, 100) / 100 * res.meta["lamp_power_W_m2"] / 1000)
        out["lamp_kWh_m2"] = kwh.groupby(kwh.index.tz_localize(None).normalize()).sum()
    return out


def energy_closure(ctx: Context, res: replay.ReplayResult) -> list[dict]:
    """Replayed against logged daily energy (lamp electricity, heating), one row each where the
    context carries the logged daily energy (grounded inputs: :mod:`glaudit.data.grounding`):
    bias and RMSE per day and the relative error over the window's logged days;
    ``closure_ok`` is whether that is within :data:`CLOSURE_LIMIT`."""
    logged = (ctx.meta.get("inputs") or {}).get("daily_energy") or []
    if not logged or not res.ok:
        return []
    log = pd.DataFrame(logged).set_index(pd.to_datetime(pd.DataFrame(logged)["date"]))
    rep = replayed_daily_energy(ctx, res)
    out = []
    for name, (col, units) in CLOSURE.items():
        if col not in log or col not in rep:
            continue
        both = pd.DataFrame({"rep": rep[col], "log": pd.to_numeric(log[col])}).dropna()
        if both.empty or both["log"].sum() <= 0:
            continue
        r = both["rep"] - both["log"]
        rel = float(r.sum() / both["log"].sum())
        out.append({"input": name, "units": units, "n": int(len(both)), "bias": float(r.mean()),
                    "rmse": float(np.sqrt((r ** 2).mean())), "relative_error": rel,
                    "closure_ok": bool(abs(rel) <= CLOSURE_LIMIT),
                    "note": f"replayed vs logged daily {name.replace('_', ' ')} over the "
                            f"window's logged days ({res.meta.get('inputs', 'gl-gym')} inputs)"})
    return out


def input_problems(tracking: list[dict]) -> list[str]:
    """The inputs whose energy closure fails (:data:`CLOSURE_LIMIT`)."""
    return [r["input"] for r in tracking if r.get("closure_ok") is False]
