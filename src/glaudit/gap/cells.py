"""Where the gap lies: hourly residuals (simulated − logged) split into channel × regime cells.

Channels and the scales that put them in objective units (the replay objective J sums the
first three): air temperature / 5 °C, RH / 20 pp, CO2 / 500 ppm; vapour pressure / 0.5 kPa is
shown beside them (derived from T and RH, so it is not part of J).

Regimes are taken from *logged* conditions of each hour (never from the simulation):

* ``day`` / ``night``: outside radiation above / at most :data:`glaudit.physics.DAY_RADIATION`;
* ``radiation 0-50`` … ``radiation 200+`` (W m-2);
* ``vents closed`` (mean opening ≤ 2 %), ``vents partly open`` (2–25 %), ``vents wide open``
  (> 25 %);
* ``screen closed`` (energy screen ≥ 50 % closed) / ``screen open``;
* ``heating on`` / ``heating off``: logged pipe temperature more than 5 °C above the logged air
  (where no pipe is logged: logged air below heating setpoint + 1 °C);
* ``lamps on`` (≥ 50 %) / ``lamps off``;
* ``hours 00-04`` … ``hours 20-24`` (local clock of the log).

A family whose channel is not logged is left out. The *share* of a cell is its sum of squared
residuals (objective units) divided by the sum over all hours of the three J channels; cells of
one family partition the hours, so the shares of one family sum to the channel's share.
Confidence intervals come from a block bootstrap over contiguous blocks of hours.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from glaudit import physics
from glaudit.data.contract import Context
from glaudit.errors import ConfigError

J_CHANNELS = ("t_air", "rh_air", "co2_air")
SCALES = {**physics.J_SCALES, "vp_air": 0.5}
UNITS = {"t_air": "°C", "rh_air": "%", "co2_air": "ppm", "vp_air": "kPa"}
CHANNELS = (*J_CHANNELS, "vp_air")
RADIATION_BINS = physics.RADIATION_BINS
VENT_CLOSED, VENT_WIDE = 2.0, 25.0   # % open
SCREEN_CLOSED = 50.0                 # % closed
PIPE_ON = 5.0                        # °C above air
LAMP_ON = 50.0                       # % on
HOUR_BIN = 4                         # hours per hour-of-day cell
ALL = "all hours"
#: The diagnosis's halves: fitted on, held out (judged on), both; and the scoring half's two
#: folds (its earlier and later bootstrap blocks), on which a tie is cross-fitted without
#: looking at the held-out half.
HALVES = ("scoring", "heldout", "all", "scoring_early", "scoring_late")


@dataclass
class Frame:
    """The logged hourly rows of one context, aligned for residuals and cells."""

    time: pd.DatetimeIndex
    obs: dict            # channel -> (n,) logged values (vp_air in kPa)
    valid: dict          # channel -> (n,) bool: valid row with a finite log
    scoring: np.ndarray  # (n,) bool: the scoring half (first, unless MIRRORED); rest held out
    block: np.ndarray    # (n,) int: bootstrap block of each hour
    regimes: dict        # regime label -> (family, (n,) bool)

    @property
    def heldout(self) -> np.ndarray:
        return ~self.scoring

    def rows(self, half: str) -> np.ndarray:
        """The rows of one of :data:`HALVES`; any other name is refused."""
        if half not in HALVES:
            raise ConfigError(f"half must be one of {HALVES}, not {half!r}")
        if half.startswith("scoring_"):
            blocks = np.unique(self.block[self.scoring])
            early = np.isin(self.block, blocks[:(len(blocks) + 1) // 2]) & self.scoring
            return early if half == "scoring_early" else self.scoring & ~early
        return {"scoring": self.scoring, "heldout": ~self.scoring,
                "all": np.ones_like(self.scoring)}[half]


def hourly_weather(ctx: Context, column: str) -> np.ndarray:
    """Hour-start means of a 5-min weather column on the context's indoor rows."""
    w = ctx.weather.set_index("time")[column]
    h = w.resample("1h", label="left", closed="left").mean()
    return h.reindex(pd.DatetimeIndex(ctx.indoor["time"])).to_numpy(float)


def regimes(ctx: Context) -> dict:
    """Regime label -> (family, bool mask over the indoor rows) from logged conditions."""
    a, ind = ctx.actions, ctx.indoor
    n = len(ind)
    out = {ALL: ("all", np.ones(n, bool))}
    rad = hourly_weather(ctx, "radiation")
    if np.isfinite(rad).any():
        day = rad > physics.DAY_RADIATION
        out["day"], out["night"] = ("day/night", day), ("day/night", np.isfinite(rad) & ~day)
        edges = RADIATION_BINS
        for lo, hi in zip(edges[:-1], edges[1:]):
            label = f"radiation {lo:.0f}-{hi:.0f}" if np.isfinite(hi) else f"radiation {lo:.0f}+"
            out[label] = ("radiation W m-2", (rad > lo if lo > 0 else rad >= lo) & (rad <= hi))
    vents = [c for c in ("vent_lee", "vent_wind") if c in a and a[c].notna().any()]
    if vents:
        v = a[vents].mean(axis=1).to_numpy(float)
        ok = np.isfinite(v)
        out["vents closed"] = ("vents", ok & (v <= VENT_CLOSED))
        out["vents partly open"] = ("vents", ok & (v > VENT_CLOSED) & (v <= VENT_WIDE))
        out["vents wide open"] = ("vents", ok & (v > VENT_WIDE))
    if "scr_energy" in a and a["scr_energy"].notna().any():
        s = a["scr_energy"].to_numpy(float)
        out["screen closed"] = ("thermal screen", np.isfinite(s) & (s >= SCREEN_CLOSED))
        out["screen open"] = ("thermal screen", np.isfinite(s) & (s < SCREEN_CLOSED))
    t_air = ind["t_air"].to_numpy(float)
    heat = None
    if "t_pipe" in a and a["t_pipe"].notna().any():
        heat = a["t_pipe"].to_numpy(float) - t_air > PIPE_ON
        known = np.isfinite(a["t_pipe"].to_numpy(float)) & np.isfinite(t_air)
    elif "t_heat_sp" in a and a["t_heat_sp"].notna().any():
        sp = a["t_heat_sp"].to_numpy(float)
        heat = t_air < sp + 1.0
        known = np.isfinite(sp) & np.isfinite(t_air)
    if heat is not None:
        out["heating on"] = ("heating", known & heat)
        out["heating off"] = ("heating", known & ~heat)
    if "lamp" in a and a["lamp"].notna().any():
        lamp = a["lamp"].to_numpy(float)
        out["lamps on"] = ("lamps", np.isfinite(lamp) & (lamp >= LAMP_ON))
        out["lamps off"] = ("lamps", np.isfinite(lamp) & (lamp < LAMP_ON))
    hour = pd.DatetimeIndex(ind["time"]).hour.to_numpy()
    for h0 in range(0, 24, HOUR_BIN):
        out[f"hours {h0:02d}-{h0 + HOUR_BIN:02d}"] = ("hour of day",
                                                      (hour >= h0) & (hour < h0 + HOUR_BIN))
    return out


def logged_vp(t_c, rh) -> np.ndarray:
    return physics.vapour_pressure(np.asarray(t_c, float), np.asarray(rh, float)) / 1000.0


#: ``Context.meta["halves"]`` of a window whose halves are swapped: its scoring half is the hours
#: from ``split_time`` on and its held-out half the hours before (the cross-fit's second
#: direction, :mod:`glaudit.gap.diagnose`).
MIRRORED = "mirrored"


def frame(ctx: Context, block_hours: int = 6) -> Frame:
    """The :class:`Frame` of a context (blocks of ``block_hours`` contiguous hours): the
    scoring half is the hours before ``split_time``, or from it on when the context's
    ``meta["halves"]`` is :data:`MIRRORED`."""
    ind = ctx.indoor
    valid = ctx.actions["valid"].to_numpy(bool) if "valid" in ctx.actions else \
        np.ones(len(ind), bool)
    obs = {c: ind[c].to_numpy(float) for c in J_CHANNELS}
    obs["vp_air"] = logged_vp(obs["t_air"], obs["rh_air"])
    time = pd.DatetimeIndex(ind["time"])
    hours = ((time - time[0]).total_seconds() // 3600).to_numpy().astype(int)
    before = np.asarray(time < ctx.split_time)
    scoring = ~before if ctx.meta.get("halves") == MIRRORED else before
    return Frame(time, obs, {c: valid & np.isfinite(v) for c, v in obs.items()},
                 scoring, hours // block_hours, regimes(ctx))


def simulated(hourly: pd.DataFrame) -> dict:
    """Channel arrays of a replay's hourly frame (vp_air in kPa, as :func:`frame`)."""
    sim = {c: hourly[c].to_numpy(float) for c in J_CHANNELS}
    sim["vp_air"] = logged_vp(sim["t_air"], sim["rh_air"])
    return sim


def block_sse(fr: Frame, sim: dict, rows: np.ndarray,
              reference: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per bootstrap block and J channel: sum of squared differences (channel units) between
    ``sim`` and ``reference`` (default: the log, i.e. the residuals) and their count over the
    valid ``rows``; shapes (n_blocks, 3). Blocks are numbered over the whole window."""
    ref = fr.obs if reference is None else reference
    nb = int(fr.block.max()) + 1
    sse, cnt = np.zeros((nb, len(J_CHANNELS))), np.zeros((nb, len(J_CHANNELS)))
    for j, c in enumerate(J_CHANNELS):
        m = rows & fr.valid[c] & np.isfinite(sim[c]) & np.isfinite(ref[c])
        r2 = (sim[c][m] - ref[c][m]) ** 2
        np.add.at(sse[:, j], fr.block[m], r2)
        np.add.at(cnt[:, j], fr.block[m], 1.0)
    return sse, cnt


def j_from_sse(sse: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """J = Σ_c RMSE_c / scale_c from summed SSE and counts (last axis: the J channels)."""
    scales = np.array([SCALES[c] for c in J_CHANNELS])
    with np.errstate(invalid="ignore", divide="ignore"):
        return (np.sqrt(sse / cnt) / scales).sum(axis=-1)


def objective(fr: Frame, sim: dict, half: str) -> dict:
    """J and the per-channel RMSE over the valid rows of ``half`` (scoring / heldout / all)."""
    sse, cnt = block_sse(fr, sim, fr.rows(half))
    s, n = sse.sum(axis=0), cnt.sum(axis=0)
    out = {f"rmse_{c.split('_')[0]}": float(np.sqrt(s[j] / n[j])) if n[j] else float("nan")
           for j, c in enumerate(J_CHANNELS)}
    out["J"] = float(j_from_sse(s, n))
    return out


def bootstrap_weights(n_blocks: int, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, n_blocks) multinomial block counts of a seeded block bootstrap."""
    rng = np.random.default_rng(seed)
    return rng.multinomial(n_blocks, np.full(n_blocks, 1.0 / n_blocks), size=n_boot)


def shrinkage_boot(before: tuple, after: tuple, weights: np.ndarray,
                   blocks: np.ndarray) -> tuple[float, np.ndarray]:
    """Shrinkage 1 − J_after / J_before and its block-bootstrap samples (one per row of
    ``weights``; NaN where a resample has no hours). ``before`` and ``after`` are (sse, cnt) of
    :func:`block_sse`; ``blocks`` selects the blocks that are resampled among themselves."""
    (sb, cb), (sa, ca_) = before, after
    sb, cb, sa, ca_ = sb[blocks], cb[blocks], sa[blocks], ca_[blocks]
    point = 1.0 - j_from_sse(sa.sum(0), ca_.sum(0)) / j_from_sse(sb.sum(0), cb.sum(0))
    jb = j_from_sse(weights @ sb, weights @ cb)
    ja = j_from_sse(weights @ sa, weights @ ca_)
    return float(point), 1.0 - ja / jb


def quantile_ci(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """The equal-tailed ``level`` interval of the finite ``samples`` (NaN, NaN if none)."""
    x = samples[np.isfinite(samples)]
    q = (1 - level) / 2
    lo, hi = (np.quantile(x, [q, 1 - q]) if len(x) else (np.nan, np.nan))
    return float(lo), float(hi)


def shrinkage_ci(before: tuple, after: tuple, weights: np.ndarray, blocks: np.ndarray,
                 level: float = 0.95) -> tuple[float, float, float]:
    """Held-out shrinkage 1 − J_after / J_before and its block-bootstrap CI
    (:func:`shrinkage_boot`, :func:`quantile_ci`)."""
    point, boot = shrinkage_boot(before, after, weights, blocks)
    return (point, *quantile_ci(boot, level))


def cell_table(fr: Frame, sim: dict, rows: np.ndarray, *, n_boot: int = 1000, seed: int = 0,
               level: float = 0.95) -> pd.DataFrame:
    """The gap map over ``rows``: one row per (channel, regime) with share, bias, RMSE (channel
    units), n and the block-bootstrap CI of the share; sorted by share (largest first)."""
    nb = int(fr.block.max()) + 1
    labels, fams, masks = [], [], []
    for label, (fam, m) in fr.regimes.items():
        labels.append(label), fams.append(fam), masks.append(m)
    masks = np.array(masks)  # (K regimes, n)
    total_b = np.zeros(nb)
    per = {}
    for c in CHANNELS:
        m = rows & fr.valid[c] & np.isfinite(sim[c])
        r = np.where(m, sim[c] - fr.obs[c], 0.0)
        z2 = (r / SCALES[c]) ** 2
        if c in J_CHANNELS:
            np.add.at(total_b, fr.block[m], z2[m])
        cell_sse = np.zeros((len(labels), nb))
        for k in range(len(labels)):
            mk = m & masks[k]
            np.add.at(cell_sse[k], fr.block[mk], z2[mk])
        per[c] = (m, r, cell_sse)
    w = bootstrap_weights(nb, n_boot, seed)
    tot = total_b.sum()
    boot_tot = w @ total_b
    q = (1 - level) / 2
    out = []
    for c in CHANNELS:
        m, r, cell_sse = per[c]
        boot = (w @ cell_sse.T) / np.where(boot_tot > 0, boot_tot, np.nan)[:, None]
        for k, label in enumerate(labels):
            mk = m & masks[k]
            n = int(mk.sum())
            if n == 0:
                continue
            lo, hi = np.nanquantile(boot[:, k], [q, 1 - q]) if tot > 0 else (np.nan, np.nan)
            out.append({"channel": c, "regime": label, "family": fams[k],
                        "share": float(cell_sse[k].sum() / tot) if tot > 0 else float("nan"),
                        "bias": float(r[mk].mean()), "rmse": float(np.sqrt((r[mk] ** 2).mean())),
                        "n": n, "ci_low": float(lo), "ci_high": float(hi),
                        "units": UNITS[c], "in_J": c in J_CHANNELS})
    df = pd.DataFrame(out)
    return df.sort_values(["share", "channel", "regime"], ascending=[False, True, True],
                          kind="mergesort").reset_index(drop=True)


def where(table: pd.DataFrame) -> dict:
    """The cell that holds the largest share of the gap (J channels, regimes other than
    ``all hours``)."""
    t = table[table["in_J"] & (table["regime"] != ALL)]
    if t.empty:
        return {"channel": None, "regime": None}
    top = t.iloc[0]
    return {"channel": top["channel"], "regime": top["regime"]}


def cell_means(fr: Frame, values: dict, rows: np.ndarray) -> np.ndarray:
    """Mean of ``values[c] / scale_c`` in every (J channel, regime other than all) cell."""
    out = []
    for c in J_CHANNELS:
        m = rows & fr.valid[c] & np.isfinite(values[c])
        for label, (_, mk) in fr.regimes.items():
            if label == ALL:
                continue
            sel = m & mk
            out.append(values[c][sel].mean() / SCALES[c] if sel.any() else 0.0)
    return np.asarray(out)


def decomposition(fr: Frame, sim: dict, rows: np.ndarray, max_lag_h: int = 6) -> pd.DataFrame:
    """Per channel: MSE = bias² + (σ_sim − σ_log)² + 2 σ_sim σ_log (1 − r), as shares of the
    MSE (bias, amplitude, phase), and the lag (h) at which the lagged cross-correlation of the
    anomalies peaks (positive: the simulation lags behind the log)."""
    out = []
    for c in CHANNELS:
        m = rows & fr.valid[c] & np.isfinite(sim[c])
        if m.sum() < 3:
            continue
        s, o = sim[c][m], fr.obs[c][m]
        bias = s.mean() - o.mean()
        ss, so = s.std(), o.std()
        r = float(np.corrcoef(s, o)[0, 1]) if ss > 0 and so > 0 else 0.0
        mse = float(((s - o) ** 2).mean())
        parts = np.array([bias ** 2, (ss - so) ** 2, 2 * ss * so * (1 - r)])
        lags, best = range(-max_lag_h, max_lag_h + 1), (0, -np.inf)
        full_s = np.where(m, sim[c] - s.mean(), np.nan)
        full_o = np.where(m, fr.obs[c] - o.mean(), np.nan)
        for lag in lags:
            a = full_s[lag:] if lag >= 0 else full_s[:lag]
            b = full_o[:len(full_o) - lag] if lag >= 0 else full_o[-lag:]
            ok = np.isfinite(a) & np.isfinite(b)
            if ok.sum() > 3 and a[ok].std() > 0 and b[ok].std() > 0:
                cc = np.corrcoef(a[ok], b[ok])[0, 1]
                if cc > best[1]:
                    best = (lag, cc)
        total = parts.sum() if parts.sum() > 0 else 1.0
        out.append({"channel": c, "units": UNITS[c], "n": int(m.sum()), "bias": float(bias),
                    "rmse": float(np.sqrt(mse)), "sd_sim": float(ss), "sd_log": float(so),
                    "correlation": r, "bias_share": float(parts[0] / total),
                    "amplitude_share": float(parts[1] / total),
                    "phase_share": float(parts[2] / total), "lag_hours": int(best[0]),
                    "lag_correlation": float(best[1]) if np.isfinite(best[1]) else float("nan")})
    return pd.DataFrame(out)
