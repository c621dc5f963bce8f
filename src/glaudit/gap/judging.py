"""How the diagnosis weighs fitted candidates: shrinkage of J with its block-bootstrap CI on
the selection half (``Settings.select_on``: the scoring half, or the held-out one) and on the
held-out half, the support test, forward steps, the cross-fitted tie break, how far two
candidates' predictions lie apart (aliases), and the held-out judge of a selection made on
the scoring half. See :mod:`glaudit.gap.diagnose` for the procedure these pieces make up."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from glaudit.executor import parallel_map
from glaudit.gap import cells, nulltest
from glaudit.gap.fitting import fit_task
from glaudit.gap.settings import Settings
from glaudit.gap.window import Window


@dataclass
class Judged:
    """One candidate's fit, weighed on the selection half and on the held-out half."""

    effect: str
    values: dict                   # effect -> magnitude (effect units), the fitted set
    sim: dict | None               # simulated hourly channels (None: the replay failed)
    heldout_J: float
    shrinkage: float               # 1 − J_after / J_before on the held-out half
    ci_low: float
    ci_high: float
    similarity: float              # cosine of its change with the gap over the cells
    evaluations: int
    failures: int
    supported: bool = False
    family_p: float | None = None  # family-wise max-T p (only when the gap is within noise)
    sel_shrinkage: float | None = None  # the same on the selection half (None: the held-out)
    sel_ci_low: float | None = None
    sel_ci_high: float | None = None

    @property
    def rank_shrinkage(self) -> float:
        """The shrinkage candidates are ranked and selected by (selection half)."""
        return self.shrinkage if self.sel_shrinkage is None else self.sel_shrinkage

    @property
    def rank_ci_low(self) -> float:
        return self.ci_low if self.sel_ci_low is None else self.sel_ci_low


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


def _cell_row(fr, c, label, sel, eb, ea, blocks, index, weights, q) -> dict:
    bi = np.array([index[b] for b in fr.block[sel]])
    sb, sa = np.zeros(len(blocks)), np.zeros(len(blocks))
    np.add.at(sb, bi, eb[sel])
    np.add.at(sa, bi, ea[sel])
    point = 1 - np.sqrt(sa.sum() / sb.sum()) if sb.sum() > 0 else np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = 1 - np.sqrt((weights @ sa) / (weights @ sb))
    boot = boot[np.isfinite(boot)]
    lo, hi = np.quantile(boot, [q, 1 - q]) if len(boot) else (np.nan, np.nan)
    return {"channel": c, "regime": label, "n": int(sel.sum()),
            "rmse_before": float(np.sqrt(eb[sel].mean())),
            "rmse_after": float(np.sqrt(ea[sel].mean())),
            "shrinkage": float(point), "ci_low": float(lo), "ci_high": float(hi)}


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
            if sel.any():
                out.append(_cell_row(fr, c, label, sel, eb, ea, blocks, index, weights, q))
    return pd.DataFrame(out)


def judge(w: Window, fit: dict, settings: Settings,
          family: nulltest.MaxT | None = None) -> Judged:
    """One fit (:func:`glaudit.gap.fitting.fit_task`) judged on the held-out half.
    ``family``: the within-noise max-T test, or None when the gap exceeds noise (the test is
    then not part of the support test and not run)."""
    family_p = None if family is None else family.p[fit["effect"]]
    if not fit["ok"]:
        return Judged(fit["effect"], fit["values"], None, np.nan, np.nan, np.nan, np.nan, 0.0,
                      fit["evaluations"], fit["failures"] + 1, family_p=family_p)
    fr, sim = w.frame, fit["sim"]
    after = cells.block_sse(fr, sim, fr.heldout)
    point, lo, hi = cells.shrinkage_ci(w.base_sse, after, w.weights, w.heldout_blocks,
                                       settings.level)
    sel = (None, None, None)
    if w.sel is not None:
        v = w.sel
        sel = cells.shrinkage_ci(v.base_sse, cells.block_sse(fr, sim, fr.rows(v.name)),
                                 v.weights, v.blocks, settings.level)
    return Judged(fit["effect"], fit["values"], sim, cells.objective(fr, sim, "heldout")["J"],
                  point, lo, hi, similarity(fr, sim, w.sim0), fit["evaluations"],
                  fit["failures"], family_p=family_p, sel_shrinkage=sel[0],
                  sel_ci_low=sel[1], sel_ci_high=sel[2])


def passes(c: Judged, gap_exceeds_noise: bool, settings: Settings) -> bool:
    """The support test of one candidate on the selection half: a shrinkage CI above zero and
    at least ``min_shrinkage``. Selecting on the held-out half (``select_on`` ``heldout``),
    within noise also a family-wise max-T p of at most ``family_alpha``; selecting on the
    scoring half, the held-out judge (:func:`heldout_judge`) tests what was selected."""
    lo, point = c.rank_ci_low, c.rank_shrinkage
    if not (lo is not None and np.isfinite(lo) and lo > 0 and point >= settings.min_shrinkage):
        return False
    if settings.select_on == "scoring":
        return True
    return bool(gap_exceeds_noise
                or (c.family_p is not None and c.family_p <= settings.family_alpha))


def heldout_j(sse: tuple) -> float:
    """Held-out J from the per-block (sse, count) of :func:`glaudit.gap.cells.block_sse`."""
    return float(cells.j_from_sse(sse[0].sum(0), sse[1].sum(0)))


def forward_step(w: Window, selected: dict, pool: list[str], current_sse: tuple,
                 settings: Settings, progress: bool):
    """Try each of ``pool`` on top of ``selected``; the best one, as (fit, shrinkage, ci_low,
    ci_high), if its further shrinkage on the selection half (``current_sse``: that half's
    per-block (sse, count) so far) has a CI excluding zero and removes at least
    ``min_step_gain`` of that half's J_before; else None."""
    fits = parallel_map(fit_task, [(w.ctx, w.fp, n, selected, settings) for n in pool],
                        n_jobs=settings.n_jobs, desc=f"step {len(selected) + 1}",
                        progress=progress)
    v = w.selection
    best = None
    for f in fits:
        if not f["ok"]:
            continue
        after = cells.block_sse(w.frame, f["sim"], w.frame.rows(v.name))
        point, lo, hi = cells.shrinkage_ci(current_sse, after, v.weights, v.blocks,
                                           settings.level)
        if best is None or point > best[1]:
            best = (f, point, lo, hi)
    if best is None:
        return None
    gain = best[1] * heldout_j(current_sse) / v.j_before  # the step's share of J_before
    if best[2] > 0 and gain >= settings.min_step_gain:
        return best
    return None


def complementary(w: Window, top: Judged, runner: Judged, settings: Settings, progress: bool):
    """The forward step that adds ``runner`` to ``top`` (the two within the margin), judged
    against ``top`` alone: the pair is complementary only if it shrinks the gap of the
    selection half further than the top candidate does. Returns the step or None."""
    top_sse = cells.block_sse(w.frame, top.sim, w.frame.rows(w.selection.name))
    return forward_step(w, dict(top.values), [runner.effect], top_sse, settings, progress)


def _crossfit_folds(w: Window, cands: list, settings: Settings, progress: bool):
    """Per candidate the two (simulation, rows it predicts) of the cross-fit, or None, and the
    rows the shrinkage is taken over. Selecting on the held-out half: the scoring-half fit
    predicts the held-out hours and a refit on the held-out half the scoring hours (the whole
    window). Selecting on the scoring half: a fit on its earlier blocks predicts its later ones
    and the reverse (the scoring half only; the held-out half is not looked at)."""
    fr = w.frame
    if settings.select_on == "scoring":
        folds = ("scoring_early", "scoring_late")
        fits = parallel_map(fit_task, [(w.ctx, w.fp, c.effect, {}, settings, f)
                                       for c in cands for f in folds],
                            n_jobs=settings.n_jobs, desc="tie: scoring folds",
                            progress=progress)
        out = []
        for i, _ in enumerate(cands):
            early, late = fits[2 * i], fits[2 * i + 1]
            out.append(None if not (early["ok"] and late["ok"]) else
                       [(early["sim"], fr.rows("scoring_late")),
                        (late["sim"], fr.rows("scoring_early"))])
        return out, fr.rows("scoring")
    fits = parallel_map(fit_task, [(w.ctx, w.fp, c.effect, {}, settings, "heldout")
                                   for c in cands],
                        n_jobs=settings.n_jobs, desc="tie: reverse fold", progress=progress)
    return ([None if not f["ok"] or c.sim is None else
             [(c.sim, fr.heldout), (f["sim"], fr.scoring)] for c, f in zip(cands, fits)],
            fr.rows("all"))


def cross_fitted(w: Window, cands: list, settings: Settings, progress: bool = False) -> dict:
    """Shrinkage of J with each part predicted by a magnitude fitted on the other (two-fold
    cross-fitting, :func:`_crossfit_folds`): over the whole window when selecting on the
    held-out half, over the scoring half's two folds when selecting on the scoring half. Used
    only to break a tie on the selection half, with more evidence than one fit gives. Returns
    ``shrinkage``, ``ci_low`` and ``ci_high`` per candidate, and ``diff`` = (point, ci_low,
    ci_high) of the paired difference shrinkage[0] − shrinkage[1]; every CI from one block
    bootstrap over the blocks of those rows (the same resamples for both candidates, so that
    the difference is paired)."""
    fr = w.frame
    folds, over = _crossfit_folds(w, cands, settings, progress)
    blocks = np.unique(fr.block[over])
    weights = cells.bootstrap_weights(len(blocks), settings.n_boot, settings.seed + 3)
    base = cells.block_sse(fr, w.sim0, over)
    out = {"shrinkage": [], "ci_low": [], "ci_high": []}
    boots = []
    for parts in folds:
        if parts is None:
            for k in out:
                out[k].append(np.nan)
            boots.append(None)
            continue
        (sa, na), (sb, nb) = (cells.block_sse(fr, sim, rows) for sim, rows in parts)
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


def resolve_tie(top: Judged, runner: Judged, crossfit: dict, gap_exceeds_noise: bool,
                settings: Settings) -> Judged | None:
    """The candidate of a tie that the cross-fitted evidence (:func:`cross_fitted`) supports,
    or None: ahead of the other by ``margin`` with the paired difference's CI excluding zero,
    at least ``min_shrinkage`` with its own CI excluding zero, and passing the support test
    (:func:`passes`, on the selection half) itself."""
    d, d_lo, d_hi = crossfit["diff"]
    if not np.isfinite(d):
        return None
    i, lead = (0, top) if d >= 0 else (1, runner)
    lead_lo = d_lo if i == 0 else -d_hi   # CI of (leader − other)
    s_lead, lo_lead = crossfit["shrinkage"][i], crossfit["ci_low"][i]
    if (np.isfinite(lo_lead) and lo_lead > 0 and s_lead >= settings.min_shrinkage
            and abs(d) >= settings.margin and lead_lo > 0
            and passes(lead, gap_exceeds_noise, settings)):
        return lead
    return None


def alias_half(settings: Settings) -> str:
    """The hours over which two candidates' predictions are compared for aliases: the scoring
    half when selecting there (what that half cannot tell apart), else the whole window."""
    return "scoring" if settings.select_on == "scoring" else "all"


def prediction_distance(fr: cells.Frame, sim_a: dict, sim_b: dict, half: str = "all") -> float:
    """How far apart two simulations lie, in the units of J: Σ_c RMSE_c(a − b) / scale_c over
    the valid hours of ``half`` (default the whole window; 0 = the same prediction; a channel
    with no hour in common counts 0)."""
    sse, cnt = cells.block_sse(fr, sim_a, fr.rows(half), reference=sim_b)
    s, n = sse.sum(axis=0), cnt.sum(axis=0)
    return float(cells.j_from_sse(np.where(n > 0, s, 0.0), np.where(n > 0, n, 1.0)))


def alias_measures(fr: cells.Frame, sim_a: dict, sim_b: dict, sim0: dict, j_noise: float,
                   half: str = "all") -> dict:
    """How far two candidates' fitted predictions lie apart over ``half``: in J
    (``distance_J``), over the measurement-noise J (``distance_over_noise``) and as a share of
    the size of the first one's change to the default simulation (``relative_distance``: 0 =
    the second reproduces the first's change exactly, 1 = it reproduces none of it)."""
    d = prediction_distance(fr, sim_a, sim_b, half)
    size = prediction_distance(fr, sim_a, sim0, half)
    return {"distance_J": d, "distance_over_noise": d / j_noise if j_noise > 0 else np.inf,
            "relative_distance": d / size if size > 0 else np.inf}


def is_alias(m: dict, settings: Settings) -> bool:
    """Aliases: the second candidate reproduces all but ``alias_ratio`` of the first one's
    change (their sensitivity patterns over the window are near-collinear)."""
    return bool(m["relative_distance"] <= settings.alias_ratio)


def identifiability(w: Window, lead: Judged, judged: list, exclude: set, settings: Settings,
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
                or not passes(c, w.gap_exceeds_noise, settings):
            continue
        m = known.get(c.effect) or alias_measures(w.frame, lead.sim, c.sim, w.sim0, w.j_noise,
                                                  alias_half(settings))
        out.append({"effect": c.effect, "magnitude": c.values.get(c.effect),
                    "heldout_shrinkage": c.shrinkage, "selection_shrinkage": c.rank_shrinkage,
                    **m, "alias": is_alias(m, settings)})
    return out
