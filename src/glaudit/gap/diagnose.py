"""Sim-to-real gap diagnosis of one context: where the gap lies, which named effect causes it,
and how far the held-out gap shrinks once it is added.

The procedure (all thresholds in :class:`Settings`, fixed on the tuning twins of
``benchmarks/gap_benchmark.py`` before its reported run):

1. **Where.** Replay the logged actions through default GreenLight; hourly residuals
   (simulated − logged) are split into channel × regime cells (:mod:`glaudit.gap.cells`) with
   block-bootstrap CIs; per channel the MSE is split into bias, amplitude and phase. The
   replay's own input tracking (pipe temperature, CO2 dosing) is reported apart.
2. **Which.** Every candidate effect's magnitude is fitted on the *scoring* half (bounded
   scalar optimisation, ``scipy.optimize.minimize_scalar``, in the effect's fitting coordinate)
   and judged on the *held-out* half: shrinkage = 1 − J_after / J_before with a block-bootstrap
   CI, per cell too, and the cosine similarity of its sensitivity pattern over the cells with
   the observed gap. The top candidate is *supported* when its shrinkage CI excludes zero, its
   shrinkage is at least ``min_shrinkage`` and it beats the runner-up by ``margin`` — or, when
   it does not, the runner-up, fitted on top of it, shrinks the held-out gap further than the
   top candidate alone (by ``min_step_gain`` of J_before, CI excluding zero: the two are
   complementary, not alternatives). Two within the margin that are not complementary are
   *aliases* when the runner-up, fitted, reproduces all but ``alias_ratio`` of the top
   candidate's change to the simulation over the whole window (:func:`alias_measures`, in the
   units of J): the window moves the simulation so nearly alike under either (wind-driven
   ventilation and discharge coefficient when wind dominates the stack effect, say) that its
   log cannot tell them apart; the top one is selected and the verdict names the group.
   Otherwise they are alternatives that one half cannot tell apart: both are refitted on the
   held-out half and judged on the scoring half, and the one whose shrinkage over the whole
   window, each half predicted by the magnitude fitted on the other (:func:`cross_fitted`), is
   ahead by the margin, with its own CI and the paired difference's CI excluding zero, is
   supported (``tie_break`` records both); otherwise the two are *ambiguous*
   (``verdict.ambiguous`` names them) and neither is supported. Whichever way the first effect
   is chosen, every other candidate that passes the support test is compared with it
   (``identifiability``), and those within ``alias_ratio`` are its aliases
   (``verdict.aliases``): the verdict names a group, not one effect, when the data cannot. When
   the held-out gap does not exceed measurement noise (J_before ≤ ``none_factor`` × J_noise)
   the existence of a gap is itself in question, and the top candidate must also pass a
   family-wise test over the library (:mod:`glaudit.gap.nulltest`): its max-T p under the
   diagnosis's noise model, the share of ``n_null_draws`` noise series in which some candidate,
   fitted on the scoring half, shrinks the held-out gap as much, must be at most
   ``family_alpha``. Under that noise model the chance that trying every effect on pure noise
   passes one is ``family_alpha``, however few held-out blocks there are (a bound from a block
   bootstrap of the held-out half would not be: its six 6-hour blocks rarely reach the far
   tail). Greedy forward selection then adds effects (each new one fitted
   with the selected ones, then all refitted by one coordinate sweep) while the held-out J
   still falls by at least ``min_step_gain`` with a CI excluding zero.
3. **How far.** Held-out J before and after, per channel and per cell. The verdict names the
   first selected effect when what is left of the held-out gap is within measurement noise,
   J_after ≤ ``residual_factor`` × J_noise (J_noise from :mod:`glaudit.gap.noise`), or when
   the selection removes at least ``min_explained`` of the gap above noise,
   ``explained_above_noise`` = (J_before − J_after) / (J_before − J_noise) (J_noise is
   estimated from the hour-to-hour changes of the residual against the default simulation,
   :func:`glaudit.gap.noise.estimate_noise_sd`; a large gap of which all but a rest somewhat
   above noise is removed is judged by the share removed); otherwise it is
   ``unexplained`` (the candidates and the selection still say what each removes), and
   ``none`` when nothing is supported and the gap is within measurement noise.
"""
from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd

from glaudit import physics, provenance
from glaudit import replay as R
from glaudit.data.contract import Context
from glaudit.errors import DataError, GlauditError
from glaudit.gap import cells
from glaudit.gap import effects as E
from glaudit.gap import nulltest
from glaudit.gap.noise import estimate_noise_sd, noise_j

PENALTY = 1e3  # objective of a candidate whose replay failed (counted, never fatal)
#: Replays kept per worker process (about 60 kB each for a 3-day window): enough for a whole
#: diagnosis within noise, its continuous fits and the family-wise test's grid included.
RAW_CACHE_SIZE = 2048


class SolverError(GlauditError):
    """The replay of the context itself failed; nothing can be diagnosed."""


@dataclass(frozen=True)
class Settings:
    """Every choice of the diagnosis (recorded in ``diagnosis.json``)."""

    effects: tuple = ()           # () = the whole library
    seed: int = 0
    block_hours: int = 6          # bootstrap block: contiguous hours
    n_boot: int = 1000
    level: float = 0.95
    fit_xatol: float = 0.01       # in the 0..1 fitting coordinate
    min_shrinkage: float = 0.05   # held-out shrinkage of a supported effect
    margin: float = 0.02          # over the runner-up's shrinkage
    min_step_gain: float = 0.05   # further held-out shrinkage per added effect (of J_before)
    none_factor: float = 1.3      # gap within noise: J_before <= none_factor * J_noise
    family_alpha: float = 0.01    # within noise: family-wise level of the max-T test
    n_null_draws: int = 4000      # noise series of the max-T test (glaudit.gap.nulltest)
    residual_factor: float = 1.5  # explained: held-out J_after <= residual_factor * J_noise
    min_explained: float = 0.8    # ... or explained_above_noise >= min_explained
    alias_ratio: float = 0.3      # aliases: reproduces all but this share of the lead's change
    max_effects: int = 3
    pool: int = 4                 # candidates tried at each forward step
    min_half_hours: int = 12      # valid hourly rows per half and channel
    n_jobs: int | None = None     # how, not what: left out of :meth:`identity`

    def identity(self) -> dict:
        """The settings a result depends on (all but ``n_jobs``, which changes only how fast it
        is computed): what cache keys hash."""
        d = asdict(self)
        d.pop("n_jobs")
        return d


# ----------------------------------------------------------------- evaluation (in workers)
_RAW: dict = {}


def fingerprint(ctx: Context) -> str:
    """Hash of what a replay depends on (weather and actions), for per-process caching."""
    h = hashlib.sha256()
    for f in (ctx.weather, ctx.actions):
        h.update(pd.util.hash_pandas_object(f, index=False).to_numpy().tobytes())
    return h.hexdigest()[:16]


def _split(values: dict) -> tuple[dict, dict]:
    model = {k: v for k, v in values.items() if E.get(k).kind == "model"}
    return model, {k: v for k, v in values.items() if k not in model}


def evaluate(ctx: Context, fp: str, values: dict) -> R.ReplayResult:
    """Replay with effects at magnitudes; model effects are integrated once per distinct set
    (cached in the process), sensor effects applied to that replay's states."""
    model, sensor = _split(values)
    key = (fp, tuple(sorted(model.items())))
    raw = _RAW.get(key)
    if raw is None:
        raw = R.replay(ctx, scenario=E.scenario(model))
        if len(_RAW) >= RAW_CACHE_SIZE:
            _RAW.clear()
        _RAW[key] = raw
    if not sensor or not raw.ok:
        return raw
    return R.observe(raw, ctx, E.scenario(sensor).observe)


def _fit(ctx, fp, fr, name, fixed, settings, half="scoring") -> tuple[float, float, int, int]:
    """Fit one effect's magnitude on ``half`` (the scoring half, or the held-out one for the
    reverse fold of a tie) with ``fixed`` effects held."""
    from scipy.optimize import minimize_scalar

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
    v, j, nfev, fails = _fit(ctx, fp, fr, new, values, settings, half)
    values[new] = v
    for name in selected:
        others = {k: x for k, x in values.items() if k != name}
        v, j, n2, f2 = _fit(ctx, fp, fr, name, others, settings, half)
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


# ----------------------------------------------------------------- judging (main process)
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


def _diff(a: dict, b: dict) -> dict:
    return {c: a[c] - b[c] for c in cells.J_CHANNELS}


def similarity(fr: cells.Frame, sim_effect: dict, sim_base: dict) -> float:
    """Cosine similarity over the cells of the effect's change to the simulation and the
    observed gap (log − simulation): 1 = the effect moves the simulation exactly where, and in
    the direction, the log lies."""
    rows = fr.rows("all")
    a = cells.cell_means(fr, _diff(sim_effect, sim_base), rows)
    b = cells.cell_means(fr, _diff(fr.obs, sim_base), rows)
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    return float(a @ b / (na * nb)) if na > 0 and nb > 0 else 0.0


def cell_shrinkage(fr: cells.Frame, before: dict, after: dict, weights: np.ndarray,
                   level: float) -> pd.DataFrame:
    """Held-out RMSE per (J channel, regime) before and after, the shrinkage
    1 − RMSE_after / RMSE_before and its block-bootstrap CI."""
    rows = fr.heldout
    blocks = np.unique(fr.block[rows])
    index = {b: i for i, b in enumerate(blocks)}
    q = (1 - level) / 2
    out = []
    for c in cells.J_CHANNELS:
        m = rows & fr.valid[c] & np.isfinite(before[c]) & np.isfinite(after[c])
        eb = (before[c] - fr.obs[c]) ** 2
        ea = (after[c] - fr.obs[c]) ** 2
        for label, (_, mk) in fr.regimes.items():
            sel = m & mk
            n = int(sel.sum())
            if n == 0:
                continue
            bi = np.array([index[b] for b in fr.block[sel]])
            sb, sa = np.zeros(len(blocks)), np.zeros(len(blocks))
            np.add.at(sb, bi, eb[sel])
            np.add.at(sa, bi, ea[sel])
            point = 1 - np.sqrt(sa.sum() / sb.sum()) if sb.sum() > 0 else np.nan
            with np.errstate(invalid="ignore", divide="ignore"):
                boot = 1 - np.sqrt((weights @ sa) / (weights @ sb))
            boot = boot[np.isfinite(boot)]
            lo, hi = np.quantile(boot, [q, 1 - q]) if len(boot) else (np.nan, np.nan)
            out.append({"channel": c, "regime": label, "n": n,
                        "rmse_before": float(np.sqrt(eb[sel].mean())),
                        "rmse_after": float(np.sqrt(ea[sel].mean())),
                        "shrinkage": float(point), "ci_low": float(lo), "ci_high": float(hi)})
    return pd.DataFrame(out)


@dataclass
class _Judged:
    effect: str
    values: dict
    sim: dict | None
    heldout_J: float
    shrinkage: float
    ci_low: float
    ci_high: float
    similarity: float
    evaluations: int
    failures: int
    supported: bool = False
    family_p: float | None = None  # family-wise max-T p (only when the gap is within noise)


def _judge(fr, fit, base_sse, sim_base, weights, hob, settings,
           family: nulltest.MaxT | None = None) -> _Judged:
    """``family``: the within-noise max-T test, or None when the gap exceeds noise (the test
    is then not part of the support test and not run)."""
    family_p = None if family is None else family.p[fit["effect"]]
    if not fit["ok"]:
        return _Judged(fit["effect"], fit["values"], None, np.nan, np.nan, np.nan, np.nan, 0.0,
                       fit["evaluations"], fit["failures"] + 1, family_p=family_p)
    sim = fit["sim"]
    after = cells.block_sse(fr, sim, fr.heldout)
    point, lo, hi = cells.shrinkage_ci(base_sse, after, weights, hob, settings.level)
    return _Judged(fit["effect"], fit["values"], sim, cells.objective(fr, sim, "heldout")["J"],
                   point, lo, hi, similarity(fr, sim, sim_base), fit["evaluations"],
                   fit["failures"], family_p=family_p)


def _passes(c: _Judged, gap_ok: bool, settings: Settings) -> bool:
    """The support test of one candidate (see the module doc): a held-out shrinkage CI above
    zero and at least ``min_shrinkage``; within noise also a family-wise max-T p of at most
    ``family_alpha``."""
    if not (np.isfinite(c.ci_low) and c.ci_low > 0 and c.shrinkage >= settings.min_shrinkage):
        return False
    return bool(gap_ok or (c.family_p is not None and c.family_p <= settings.family_alpha))


def _heldout_j(sse: tuple) -> float:
    """Held-out J from the per-block (sse, count) of :func:`glaudit.gap.cells.block_sse`."""
    return float(cells.j_from_sse(sse[0].sum(0), sse[1].sum(0)))


def _forward_step(ctx, fp, fr, selected: dict, pool: list[str], current_sse, weights, hob,
                  settings, progress, j_before):
    """Try each of ``pool`` on top of ``selected``; the best one if its further held-out
    shrinkage has a CI excluding zero and removes at least ``min_step_gain`` of J_before."""
    from glaudit.executor import parallel_map

    fits = parallel_map(fit_task, [(ctx, fp, n, selected, settings) for n in pool],
                        n_jobs=settings.n_jobs, desc=f"step {len(selected) + 1}",
                        progress=progress)
    best = None
    for f in fits:
        if not f["ok"]:
            continue
        after = cells.block_sse(fr, f["sim"], fr.heldout)
        point, lo, hi = cells.shrinkage_ci(current_sse, after, weights, hob, settings.level)
        if best is None or point > best[1]:
            best = (f, point, lo, hi)
    if best is None:
        return None
    j_cur = _heldout_j(current_sse)
    gain = best[1] * j_cur / j_before  # the step's held-out J reduction as a share of J_before
    if best[2] > 0 and gain >= settings.min_step_gain:
        return best
    return None


def _complementary(ctx, fp, fr, top: _Judged, runner: _Judged, weights, hob, settings,
                   progress, j_before):
    """The forward step that adds ``runner`` to ``top`` (the two within the margin), judged
    against ``top`` alone: the pair is complementary only if it shrinks the held-out gap
    further than the top candidate does. Returns the step or None."""
    top_sse = cells.block_sse(fr, top.sim, fr.heldout)
    return _forward_step(ctx, fp, fr, dict(top.values), [runner.effect], top_sse, weights, hob,
                         settings, progress, j_before)


def cross_fitted(ctx, fp, fr, cands: list, sim0: dict, settings: Settings, progress=False):
    """Shrinkage of J over the *whole* window with each half predicted by a magnitude fitted on
    the other: each candidate's scoring-half fit judged on the held-out hours, and its refit on
    the held-out half judged on the scoring hours (two-fold cross-fitting). Used only to break a
    tie on the held-out half, with twice its evidence. Returns ``shrinkage``, ``ci_low`` and
    ``ci_high`` per candidate, and ``diff`` = (point, ci_low, ci_high) of the paired difference
    shrinkage[0] − shrinkage[1]; every CI from one block bootstrap over the window's blocks
    (the same resamples for both candidates, so that the difference is paired)."""
    from glaudit.executor import parallel_map

    fits = parallel_map(fit_task, [(ctx, fp, c.effect, {}, settings, "heldout") for c in cands],
                        n_jobs=settings.n_jobs, desc="tie: reverse fold", progress=progress)
    blocks = np.unique(fr.block)
    weights = cells.bootstrap_weights(len(blocks), settings.n_boot, settings.seed + 3)
    base = cells.block_sse(fr, sim0, fr.rows("all"))
    out = {"shrinkage": [], "ci_low": [], "ci_high": []}
    boots = []
    for c, f in zip(cands, fits):
        if not f["ok"] or c.sim is None:
            for k in out:
                out[k].append(np.nan)
            boots.append(None)
            continue
        sa, na = cells.block_sse(fr, c.sim, fr.heldout)      # scoring-half fit, held-out hours
        sb, nb = cells.block_sse(fr, f["sim"], fr.scoring)   # held-out-half fit, scoring hours
        s, boot = cells.shrinkage_boot(base, (sa + sb, na + nb), weights, blocks)
        lo, hi = cells.quantile_ci(boot, settings.level)
        out["shrinkage"].append(s)
        out["ci_low"].append(lo)
        out["ci_high"].append(hi)
        boots.append(boot)
    diff = (np.nan, np.nan, np.nan)
    if len(boots) == 2 and boots[0] is not None and boots[1] is not None:
        lo, hi = cells.quantile_ci(boots[0] - boots[1], settings.level)
        if np.isfinite(lo):
            diff = (out["shrinkage"][0] - out["shrinkage"][1], lo, hi)
    out["diff"] = tuple(float(x) for x in diff)
    return out


def resolve_tie(top: _Judged, runner: _Judged, cf: dict, gap_ok: bool,
                settings: Settings) -> _Judged | None:
    """The candidate of a tie that the cross-fitted evidence ``cf`` (:func:`cross_fitted`)
    supports, or None: ahead of the other by ``margin`` with the paired difference's CI
    excluding zero, at least ``min_shrinkage`` with its own CI excluding zero, and passing the
    held-out support test itself."""
    d, d_lo, d_hi = cf["diff"]
    if not np.isfinite(d):
        return None
    i, lead = (0, top) if d >= 0 else (1, runner)
    lead_lo = d_lo if i == 0 else -d_hi   # CI of (leader − other)
    s_lead, lo_lead = cf["shrinkage"][i], cf["ci_low"][i]
    if (np.isfinite(lo_lead) and lo_lead > 0 and s_lead >= settings.min_shrinkage
            and abs(d) >= settings.margin and lead_lo > 0 and _passes(lead, gap_ok, settings)):
        return lead
    return None


def prediction_distance(fr: cells.Frame, sim_a: dict, sim_b: dict) -> float:
    """How far apart two simulations lie, in the units of J: Σ_c RMSE_c(a − b) / scale_c over
    the valid hours of the whole window (0 = the same prediction; a channel with no hour in
    common counts 0)."""
    sse, cnt = cells.block_sse(fr, sim_a, fr.rows("all"), reference=sim_b)
    s, n = sse.sum(axis=0), cnt.sum(axis=0)
    return float(cells.j_from_sse(np.where(n > 0, s, 0.0), np.where(n > 0, n, 1.0)))


def alias_measures(fr: cells.Frame, sim_a: dict, sim_b: dict, sim0: dict, j_noise: float) -> dict:
    """How far two candidates' fitted predictions lie apart: in J (``distance_J``), over the
    measurement-noise J (``distance_over_noise``) and as a share of the size of the first one's
    change to the default simulation (``relative_distance``: 0 = the second reproduces the
    first's change exactly, 1 = it reproduces none of it)."""
    d = prediction_distance(fr, sim_a, sim_b)
    size = prediction_distance(fr, sim_a, sim0)
    return {"distance_J": d, "distance_over_noise": d / j_noise if j_noise > 0 else np.inf,
            "relative_distance": d / size if size > 0 else np.inf}


def is_alias(m: dict, settings: Settings) -> bool:
    """Aliases: the second candidate reproduces all but ``alias_ratio`` of the first one's
    change (their sensitivity patterns over the window are near-collinear)."""
    return bool(m["relative_distance"] <= settings.alias_ratio)


def identifiability(fr: cells.Frame, lead: _Judged, judged: list, exclude: set, sim0: dict,
                    j_noise: float, gap_ok: bool, settings: Settings,
                    known: dict | None = None) -> list[dict]:
    """Every other candidate that passes the support test itself, with how far its fitted
    prediction lies from the lead's (:func:`alias_measures`); ``alias`` (:func:`is_alias`)
    when this window moves the simulation so nearly alike under either that its log cannot
    tell one from the other. ``known``: effect -> its measures against the lead, already
    computed (those of a tie's runner-up)."""
    known = known or {}
    out = []
    if lead.sim is None:
        return out
    for c in judged:
        if c.effect == lead.effect or c.effect in exclude or c.sim is None \
                or not _passes(c, gap_ok, settings):
            continue
        m = known.get(c.effect) or alias_measures(fr, lead.sim, c.sim, sim0, j_noise)
        out.append({"effect": c.effect, "magnitude": c.values.get(c.effect),
                    "heldout_shrinkage": c.shrinkage, **m, "alias": is_alias(m, settings)})
    return out


def name_verdict(selected: dict, gap_ok: bool, j_after: float, j_noise: float,
                 explained: float, settings: Settings) -> str:
    """``verdict.effect``: the first selected effect when what is left is within noise
    (J_after ≤ ``residual_factor`` × J_noise) or the selection removes at least
    ``min_explained`` of the gap above noise; ``unexplained`` otherwise; with nothing
    selected, ``none`` when the gap is within noise and ``unexplained`` when it is not."""
    if not selected:
        return "unexplained" if gap_ok else "none"
    if j_after <= settings.residual_factor * j_noise or explained >= settings.min_explained:
        return next(iter(selected))
    return "unexplained"


def input_tracking(ctx: Context, res: R.ReplayResult) -> list[dict]:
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

    if "t_pipe" in a and a["t_pipe"].notna().any():
        row("t_pipe", "°C", h["t_pipe"].to_numpy(float), a["t_pipe"].to_numpy(float),
            "replayed pipe temperature (the logged one, prescribed: hourly means of "
            "end-of-step states) vs logged")
    if res.meta.get("boiler_mode", "").startswith("off"):
        out.append({"input": "heating", "units": "-", "n": 0, "bias": None, "rmse": None,
                    "note": "no pipe temperature or heating setpoint logged: the replayed "
                            "boiler stays off, so cold-hour residuals may be a missing input"})
    if "co2_dos" in a and a["co2_dos"].notna().any():
        cap = res.meta.get("co2_capacity_kg_m2_h", np.nan)
        row("co2_dos", "kg m-2 h-1", h["u_co2"].to_numpy(float) * cap,
            a["co2_dos"].to_numpy(float), "delivered CO2 dose (valve x capacity) vs logged")
    return out


def diagnose(ctx: Context, settings: Settings = Settings(), *, progress: bool = True,
             source=None) -> dict:
    """Diagnose one context; returns the content of ``diagnosis.json`` (see module doc)."""
    from glaudit.executor import parallel_map

    chosen = E.names(list(settings.effects) or "all")
    settings = replace(settings, effects=tuple(chosen))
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
    gap_map = cells.cell_table(fr, sim0, fr.rows("all"), n_boot=settings.n_boot,
                           seed=settings.seed, level=settings.level)
    hob = np.unique(fr.block[fr.heldout])
    weights = cells.bootstrap_weights(len(hob), settings.n_boot, settings.seed + 1)
    base_sse = cells.block_sse(fr, sim0, fr.heldout)
    ch_before = cells.objective(fr, sim0, "heldout")
    j_before = ch_before["J"]
    gap_ok = j_before > settings.none_factor * j_noise

    fits = parallel_map(fit_task, [(ctx, fp, n, {}, settings) for n in chosen],
                        n_jobs=settings.n_jobs, desc="candidate effects", progress=progress)
    family = None
    if not gap_ok:
        grids = parallel_map(grid_task, [(ctx, fp, n) for n in chosen], n_jobs=settings.n_jobs,
                             desc="family-wise test", progress=progress)
        family = nulltest.max_t(fr, sim0, dict(zip(chosen, grids)), noise,
                                draws=settings.n_null_draws, seed=settings.seed + 2,
                                alpha=settings.family_alpha)
    judged = [_judge(fr, f, base_sse, sim0, weights, hob, settings, family) for f in fits]
    judged.sort(key=lambda c: (-c.shrinkage if np.isfinite(c.shrinkage) else np.inf, c.effect))

    selected: dict = {}
    ambiguous: list = []
    tie = None
    known = {}  # effect -> its alias measures against the top candidate, once computed
    lead = None  # the candidate whose fit the first selected effect is
    support_note = ("no candidate passes (CI includes zero or shrinkage small; within noise, "
                    "the family-wise max-T p exceeds family_alpha)")
    current_sim, current_sse = sim0, base_sse
    top = judged[0]
    runner = judged[1] if len(judged) > 1 else None
    if _passes(top, gap_ok, settings):
        if runner is None or not np.isfinite(runner.shrinkage) or \
                top.shrinkage - runner.shrinkage >= settings.margin:
            selected, current_sim, lead = dict(top.values), top.sim, top
            support_note = "beats the runner-up by the margin"
            if not gap_ok:
                support_note += (" (the gap is within measurement noise by J; the family-wise "
                                 f"max-T p over {len(chosen)} candidates is at most "
                                 f"{settings.family_alpha})")
        else:
            step = _complementary(ctx, fp, fr, top, runner, weights, hob, settings, progress,
                                  j_before)
            if step is not None:
                selected = dict(step[0]["values"])
                current_sim, lead = step[0]["sim"], top
                support_note = (f"within the margin of {runner.effect}, but the two are "
                                "complementary (the pair shrinks the held-out gap further)")
            else:
                pair = (alias_measures(fr, top.sim, runner.sim, sim0, j_noise)
                        if runner.sim is not None else None)
                if pair is not None:
                    known[runner.effect] = pair
                tie = {"effects": [top.effect, runner.effect], **(pair or {}),
                       "alias": bool(pair is not None and _passes(runner, gap_ok, settings)
                                     and is_alias(pair, settings)), "resolved": None}
            if tie is not None and tie["alias"]:
                # aliases: the window cannot tell them apart; name the group (verdict.aliases)
                selected, current_sim, lead = dict(top.values), top.sim, top
                support_note = (f"within the margin of {runner.effect}, and the two are aliases "
                                f"in this window (fitted, it reproduces all but "
                                f"{tie['relative_distance']:.0%} of the top one's change): the "
                                "verdict names the group")
            elif tie is not None:
                # alternatives the window can tell apart in principle: let both halves speak
                cf = cross_fitted(ctx, fp, fr, [top, runner], sim0, settings, progress)
                tie.update({"crossfit_shrinkage": cf["shrinkage"],
                            "crossfit_ci_low": cf["ci_low"], "crossfit_ci_high": cf["ci_high"],
                            "crossfit_difference": list(cf["diff"])})
                lead = resolve_tie(top, runner, cf, gap_ok, settings)
                if lead is not None:
                    other = runner if lead is top else top
                    selected, current_sim = dict(lead.values), lead.sim
                    tie["resolved"] = lead.effect
                    support_note = (f"within {settings.margin} of {other.effect} on the "
                                    "held-out half and not complementary to it; ahead of it by "
                                    "the margin over the whole window, each half predicted by "
                                    "the magnitude fitted on the other (cross-fitted), with "
                                    "the paired difference's CI above zero")
                else:
                    ambiguous = [top.effect, runner.effect]
                    support_note = (f"ambiguous: within {settings.margin} of {runner.effect} "
                                    "on the held-out half, not complementary to it (the pair "
                                    "shrinks the gap no further than the top candidate alone), "
                                    "not aliases, and not ahead by the margin with a paired CI "
                                    "above zero when cross-fitted over the whole window")
        if selected:
            current_sse = cells.block_sse(fr, current_sim, fr.heldout)
            while len(selected) < settings.max_effects:
                if _heldout_j(current_sse) <= settings.none_factor * j_noise:
                    break  # what is left is within measurement noise
                pool = [c.effect for c in judged if c.effect not in selected
                        and np.isfinite(c.shrinkage) and c.shrinkage > 0][:settings.pool]
                if not pool:
                    break
                step = _forward_step(ctx, fp, fr, selected, pool, current_sse, weights, hob,
                                     settings, progress, j_before)
                if step is None:
                    break
                selected = dict(step[0]["values"])
                current_sim = step[0]["sim"]
                current_sse = cells.block_sse(fr, current_sim, fr.heldout)
    for c in judged:
        c.supported = c.effect in selected
    ident = (identifiability(fr, lead, judged, set(selected), sim0, j_noise, gap_ok, settings,
                             known if lead is top else None)
             if lead is not None else [])
    aliases = [a["effect"] for a in ident if a["alias"]]

    ch_after = cells.objective(fr, current_sim, "heldout")
    j_after = ch_after["J"]
    explained = (j_before - j_after) / (j_before - j_noise) if j_before > j_noise else 0.0
    where = cells.where(gap_map)
    verdict_effect = name_verdict(selected, gap_ok, j_after, j_noise, explained, settings)
    shrink = 1.0 - j_after / j_before if j_before > 0 else 0.0
    cell_rows = cell_shrinkage(fr, sim0, current_sim, weights, settings.level)
    candidates = []
    for rank, c in enumerate(judged, 1):
        e = E.get(c.effect)
        top_cells = []
        if c.sim is not None:
            cs = cell_shrinkage(fr, sim0, c.sim, weights, settings.level)
            cs = cs[cs["regime"] != cells.ALL].sort_values("shrinkage", ascending=False).head(3)
            top_cells = cs[["channel", "regime", "shrinkage", "ci_low", "ci_high"]].to_dict(
                "records")
        candidates.append({"rank": rank, "effect": c.effect, "units": e.units,
                           "magnitude": c.values.get(c.effect), "default": e.default,
                           "heldout_J": c.heldout_J, "heldout_shrinkage": c.shrinkage,
                           "ci_low": c.ci_low, "ci_high": c.ci_high,
                           "signature_similarity": c.similarity, "supported": c.supported,
                           "family_p": c.family_p,
                           "family_shrinkage": (None if family is None
                                                else family.shrinkage[c.effect]),
                           "evaluations": c.evaluations, "solver_failures": c.failures,
                           "best_cells": top_cells})
    return {
        "context": ctx.id,
        "window": {"start": str(fr.time[0]), "end": str(fr.time[-1]),
                   "split_time": str(ctx.split_time), "hours": len(fr.time)},
        "gap_map": gap_map.to_dict("records"),
        "channels": cells.decomposition(fr, sim0, fr.rows("all")).to_dict("records"),
        "input_tracking": input_tracking(ctx, base),
        "noise": {"sd": noise, "J_noise": j_noise,
                  "gap_exceeds_noise": bool(gap_ok),
                  "family_test": None if family is None else {
                      "method": "max-T over the candidates under the AR(1) noise model "
                                "(glaudit.gap.nulltest)",
                      "alpha": settings.family_alpha, "draws": family.draws, "phi": family.phi,
                      "critical_shrinkage": family.critical}},
        "candidates": candidates,
        "selected": [{"effect": k, "magnitude": v, "units": E.get(k).units}
                     for k, v in selected.items()],
        "support": support_note,
        "tie_break": tie,
        "verdict": {"effect": verdict_effect, "where": where, "shrinkage": shrink,
                    "explained_above_noise": explained, "ambiguous": ambiguous,
                    "aliases": aliases},
        "identifiability": ident,
        "heldout_J": {"before": j_before, "after": j_after},
        "shrinkage": {"channels": [{"channel": c,
                                    "rmse_before": ch_before[f"rmse_{c.split('_')[0]}"],
                                    "rmse_after": ch_after[f"rmse_{c.split('_')[0]}"]}
                                   for c in cells.J_CHANNELS],
                      "cells": cell_rows.to_dict("records")},
        "settings": {**asdict(settings), "effects": list(settings.effects),
                     "noise_model": "AR(1), see glaudit.gap.noise",
                     "objective": f"{physics.J_FORMULA}, hourly",
                     "halves": "scoring: hours before split_time; held out: the rest"},
        "solver_failures": int(sum(c.failures for c in judged)),
        **provenance.record(),
    }
