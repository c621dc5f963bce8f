"""Sim-to-real gap diagnosis of one context: where the gap lies, which named effect causes it,
and how far the held-out gap shrinks once it is added.

The window is split at ``split_time`` into a *scoring* half (fitted on) and a *held-out* half.
Candidates are ranked and selected on the *selection half*, ``Settings.select_on``. By
default (``crossfit``) stages 2–5 run both ways — on the window's halves and with them swapped
(:data:`glaudit.gap.cells.MIRRORED`) — and an effect is named on its cross-fitted shrinkage
over the whole window, each half predicted by the fit on the other (:func:`crossfit_judge`,
:mod:`glaudit.gap.crossfit`): every hour is judged by a fit that never saw it, with twice the
hours the held-out half alone has. ``scoring`` selects on the scoring half only, so that the
held-out half only judges what was selected (stage 5); ``heldout`` ranks, selects and judges
on the held-out half, as the engine did before issue 34; both are kept to compare. Every
statistic below that decides is computed on the selection half; every held-out figure is
reported beside it. The procedure (all thresholds in :class:`Settings`, fixed on the tuning
twins of ``benchmarks/gap_benchmark.py`` before its reported run):

1. **Where.** Replay the logged actions through default GreenLight; hourly residuals
   (simulated − logged) are split into channel × regime cells (:mod:`glaudit.gap.cells`) with
   block-bootstrap CIs; per channel the MSE is split into bias, amplitude and phase. The
   replay's own input tracking (pipe temperature, CO2 dosing) is reported apart.
2. **Which.** Every candidate effect's magnitude is fitted on the scoring half (bounded
   scalar optimisation, ``scipy.optimize.minimize_scalar``, in the effect's fitting coordinate)
   and weighed on the selection half: shrinkage = 1 − J_after / J_before with a block-bootstrap
   CI (on the scoring half an in-sample figure: each candidate has one magnitude, so they are
   compared like with like), per cell too, and the cosine similarity of its sensitivity
   pattern over the cells with the observed gap. The top candidate is *supported* when its
   shrinkage CI excludes zero, its shrinkage is at least ``min_shrinkage`` and it beats the
   runner-up by ``margin`` — or, when it does not, the runner-up, fitted on top of it, shrinks
   the gap further than the top candidate alone (by ``min_step_gain`` of J_before, CI
   excluding zero: the two are complementary, not alternatives). Two within the margin that
   are not complementary are *aliases* when the runner-up, fitted, reproduces all but
   ``alias_ratio`` of the top candidate's change to the simulation over the whole window
   (:func:`alias_measures`, in the units of J; simulations only, no log): the window moves the
   simulation so nearly alike under either (wind-driven ventilation and discharge coefficient
   when wind dominates the stack effect, say) that its log cannot tell them apart; the top one
   is selected and the verdict names the group. Otherwise they are alternatives that one fit
   cannot tell apart: both are cross-fitted (:func:`cross_fitted`: on the scoring half's two
   folds, each predicted by a fit to the other; selecting on the held-out half, over the whole
   window with the two halves as folds), and the one ahead by the margin, with its own CI and
   the paired difference's CI excluding zero, is supported (``tie_break`` records both);
   otherwise the two are *ambiguous* (``verdict.ambiguous`` names them) and neither is
   supported. Whichever way the first effect is chosen, every other candidate that passes the
   support test is compared with it (``identifiability``), and those within ``alias_ratio``
   are its aliases (``verdict.aliases``): the verdict names a group, not one effect, when the
   data cannot.
   *Energy gate* (``energy_gate``, on by default; :mod:`glaudit.gap.energy`): where the log
   measures daily lamp electricity or heating energy, each candidate is replayed at its fitted
   magnitude, and only those that close every logged energy (or, when none does, leave none
   worse than the default replay) may be the first effect or its group; forward selection adds
   only those that leave no closure worse. The logged energy is a measurement the climate fit
   never saw. The verdict's input problems are then those of the selection's replay.
3. **More effects.** Greedy forward selection adds effects (each new one fitted with the
   selected ones, then all refitted by one coordinate sweep) while the selection half's J
   still falls by at least ``min_step_gain`` with a CI excluding zero.
4. (Selecting on the held-out half only.) When the held-out gap does not exceed measurement
   noise (J_before ≤ ``none_factor`` × J_noise) the top candidate must also pass a
   family-wise test over the library (:mod:`glaudit.gap.nulltest`): its max-T p under the
   diagnosis's noise model must be at most ``family_alpha``.
5. **The held-out judge** (:func:`heldout_judge`). The first selected effect stands when its
   fit shrinks the held-out J by at least ``min_shrinkage`` with a CI excluding zero, and,
   when the held-out gap is within noise, when the selection-aware Monte Carlo p under the
   noise model (the same selection repeated on noise series) is at most ``family_alpha``: one
   test of one pre-selected effect, so no correction for the library's size is needed beyond
   what the Monte Carlo repeats. Otherwise nothing is selected, and ``judge`` records what was
   proposed and why it fell.
6. **How far.** Held-out J before and after, per channel and per cell. The verdict names the
   first selected effect when what is left of the held-out gap is within measurement noise,
   J_after ≤ ``residual_factor`` × J_noise (J_noise from :mod:`glaudit.gap.noise`), or when
   the selection removes at least ``min_explained`` of the gap above noise,
   ``explained_above_noise`` = (J_before − J_after) / (J_before − J_noise) (J_noise is
   estimated from the hour-to-hour changes of the residual against the default simulation,
   :func:`glaudit.gap.noise.estimate_noise_sd`), and that effect is not fitted at a bound of
   its physical range (there the missing effect is beyond the library's reach; under the
   cross-fit only when the other half's fit lies at the same bound, :func:`beyond_bounds`,
   since one half's fit at a bound can be that half's noise); otherwise it is ``unexplained`` (the
   candidates and the selection still say what each removes), and ``none`` when nothing is
   supported and the gap is within measurement noise.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from glaudit import physics, provenance
from glaudit.data import grounding
from glaudit.data.contract import Context
from glaudit.executor import parallel_map
from glaudit.gap import cells, energy, nulltest
from glaudit.gap import crossfit as CF
from glaudit.gap import effects as E
from glaudit.gap.fitting import evaluate, fingerprint, fit_task, grid_task
from glaudit.gap.judging import (Judged, alias_half, alias_measures, cell_shrinkage,
                                 complementary,
                                 cross_fitted, forward_step, heldout_j, identifiability,
                                 is_alias, judge, passes, resolve_tie)
from glaudit.gap.record import Candidate, Diagnosis, Selected, Verdict
from glaudit.gap.settings import Settings
from glaudit.gap.window import (SolverError, Window, energy_closure, input_problems,
                                input_tracking, prepare)

__all__ = ["Settings", "SolverError", "Diagnosis", "diagnose", "fit_candidates",
           "first_choice", "forward_selection", "heldout_judge", "name_verdict"]

NO_SUPPORT = ("no candidate passes (CI includes zero or shrinkage small; within noise, the "
              "family-wise max-T p exceeds family_alpha)")
NO_ENERGY = ("no candidate, at its fitted magnitude, leaves the logged daily energy closed or "
             "no worse than the default replay (the energy gate, glaudit.gap.energy)")


# ----------------------------------------------------------------- stage 2: candidates
def fit_candidates(w: Window, effects: list[str], settings: Settings, progress: bool
                   ) -> tuple[list[Judged], nulltest.MaxT | None]:
    """Every candidate fitted alone on the scoring half and judged on the held-out one,
    best first; within noise also the family-wise max-T test over them (else None)."""
    fits = parallel_map(fit_task, [(w.ctx, w.fp, n, {}, settings) for n in effects],
                        n_jobs=settings.n_jobs, desc="candidate effects", progress=progress)
    family = None
    if settings.select_on == "heldout" and not w.gap_exceeds_noise:
        family = family_test(w, effects, settings, progress)
    judged = [judge(w, f, settings, family) for f in fits]
    judged.sort(key=lambda c: (-c.rank_shrinkage if np.isfinite(c.rank_shrinkage) else np.inf,
                               c.effect))
    return judged, family


def family_test(w: Window, effects: list[str], settings: Settings,
                progress: bool) -> nulltest.MaxT:
    """The test of a held-out gap within measurement noise (:mod:`glaudit.gap.nulltest`)."""
    grids = parallel_map(grid_task, [(w.ctx, w.fp, n) for n in effects],
                         n_jobs=settings.n_jobs, desc="family-wise test", progress=progress)
    return nulltest.max_t(w.frame, w.sim0, dict(zip(effects, grids)), w.noise,
                          draws=settings.n_null_draws, seed=settings.seed + 2,
                          alpha=settings.family_alpha)


# ----------------------------------------------------------------- stage 3: first choice
@dataclass
class Choice:
    """The first effect (or none): the selection so far, its simulation, the candidate whose
    fit it is, and how it was decided."""

    selected: dict
    sim: dict
    lead: Judged | None
    support: str
    tie: dict | None = None
    ambiguous: list = field(default_factory=list)
    known: dict = field(default_factory=dict)   # effect -> alias measures against the top


def first_choice(w: Window, judged: list[Judged], settings: Settings, progress: bool) -> Choice:
    """The top candidate when it passes the support test and beats the runner-up by the
    margin; within the margin, :func:`_within_margin` decides."""
    top = judged[0]
    runner = judged[1] if len(judged) > 1 else None
    if not passes(top, w.gap_exceeds_noise, settings):
        return Choice({}, w.sim0, None, NO_SUPPORT)
    if runner is None or not np.isfinite(runner.rank_shrinkage) or \
            top.rank_shrinkage - runner.rank_shrinkage >= settings.margin:
        note = "beats the runner-up by the margin"
        if not w.gap_exceeds_noise and settings.select_on == "heldout":
            note += (" (the gap is within measurement noise by J; the family-wise max-T p over "
                     f"{len(judged)} candidates is at most {settings.family_alpha})")
        return Choice(dict(top.values), top.sim, top, note)
    return _within_margin(w, top, runner, settings, progress)


def _within_margin(w: Window, top: Judged, runner: Judged, settings: Settings,
                   progress: bool) -> Choice:
    """Two candidates within the margin: complementary (the pair shrinks the gap further),
    aliases (the window cannot tell them apart: the top one, naming the group), or
    alternatives, which the cross-fitted evidence of both halves resolves or leaves
    ambiguous."""
    step = complementary(w, top, runner, settings, progress)
    if step is not None:
        return Choice(dict(step[0]["values"]), step[0]["sim"], top,
                      f"within the margin of {runner.effect}, but the two are complementary "
                      "(the pair shrinks the held-out gap further)")
    pair = (alias_measures(w.frame, top.sim, runner.sim, w.sim0, w.j_noise,
                           alias_half(settings))
            if runner.sim is not None else None)
    known = {runner.effect: pair} if pair is not None else {}
    tie = {"effects": [top.effect, runner.effect], **(pair or {}),
           "alias": bool(pair is not None and passes(runner, w.gap_exceeds_noise, settings)
                         and is_alias(pair, settings)), "resolved": None}
    if tie["alias"]:
        return Choice(dict(top.values), top.sim, top,
                      f"within the margin of {runner.effect}, and the two are aliases in this "
                      f"window (fitted, it reproduces all but {tie['relative_distance']:.0%} of "
                      "the top one's change): the verdict names the group", tie, known=known)
    crossfit = cross_fitted(w, [top, runner], settings, progress)
    tie.update({"crossfit_shrinkage": crossfit["shrinkage"],
                "crossfit_ci_low": crossfit["ci_low"], "crossfit_ci_high": crossfit["ci_high"],
                "crossfit_difference": list(crossfit["diff"])})
    lead = resolve_tie(top, runner, crossfit, w.gap_exceeds_noise, settings)
    if lead is None:
        return Choice({}, w.sim0, None,
                      f"ambiguous: within {settings.margin} of {runner.effect} on the held-out "
                      "half, not complementary to it (the pair shrinks the gap no further than "
                      "the top candidate alone), not aliases, and not ahead by the margin with a "
                      "paired CI above zero when cross-fitted over the whole window", tie,
                      [top.effect, runner.effect], known)
    other = runner if lead is top else top
    tie["resolved"] = lead.effect
    return Choice(dict(lead.values), lead.sim, lead,
                  f"within {settings.margin} of {other.effect} on the held-out half and not "
                  "complementary to it; ahead of it by the margin over the whole window, each "
                  "half predicted by the magnitude fitted on the other (cross-fitted), with the "
                  "paired difference's CI above zero", tie, known=known)


# ----------------------------------------------------------------- stage 4: forward selection
def forward_selection(w: Window, judged: list[Judged], choice: Choice, settings: Settings,
                      progress: bool) -> tuple[dict, dict, list]:
    """Greedy forward selection on top of the first choice: each step adds the best of the
    ``pool`` best remaining candidates while the J of the selection half still falls by
    ``min_step_gain`` of its J_before with a CI excluding zero, up to ``max_effects``,
    stopping once what is left is within noise. Returns the selection, its simulation and
    every step's (effects, simulation), the first choice first."""
    selected, sim = choice.selected, choice.sim
    if not selected:
        return selected, sim, []
    steps = [(tuple(selected), sim)]
    rows = w.frame.rows(w.selection.name)
    sse = cells.block_sse(w.frame, sim, rows)
    while len(selected) < settings.max_effects:
        if heldout_j(sse) <= settings.none_factor * w.j_noise:
            break  # what is left is within measurement noise
        pool = [c.effect for c in judged if c.effect not in selected
                and np.isfinite(c.rank_shrinkage) and c.rank_shrinkage > 0][:settings.pool]
        if not pool:
            break
        step = forward_step(w, selected, pool, sse, settings, progress)
        if step is None:
            break
        selected, sim = dict(step[0]["values"]), step[0]["sim"]
        steps.append((tuple(selected), sim))
        sse = cells.block_sse(w.frame, sim, rows)
    return selected, sim, steps


# ----------------------------------------------------------------- stage 5: held-out judge
@dataclass
class Judgement:
    """What the held-out half says of the selection made on the scoring half: ``record`` (for
    ``diagnosis.json``), the selection and simulation that stand (empty and the default when
    no member of the first effect's group is confirmed), and the first effect standing."""

    record: dict
    selected: dict
    sim: dict
    lead: Judged | None
    family: nulltest.MaxT | None = None   # the Monte Carlo test, when it was run


def _step_rows(w: Window, steps: list, settings: Settings) -> list[dict]:
    """Each forward step's held-out shrinkage over the step before, with its CI."""
    fr, rows = w.frame, []
    prev = w.base_sse
    for effects, step_sim in steps:
        after = cells.block_sse(fr, step_sim, fr.heldout)
        point, lo, hi = cells.shrinkage_ci(prev, after, w.weights, w.heldout_blocks,
                                           settings.level)
        rows.append({"effects": list(effects), "heldout_shrinkage": point, "ci_low": lo,
                     "ci_high": hi})
        prev = after
    return rows


def _member_tests(w: Window, members: list[Judged], settings: Settings) -> list[dict]:
    """Each member of the first effect's group (itself and its aliases on the scoring half)
    tested on the held-out half: shrinkage at least ``min_shrinkage`` with a CI excluding
    zero, the CI widened to ``1 − (1 − level) / k`` for a group of k (Bonferroni)."""
    level = 1.0 - (1.0 - settings.level) / len(members)
    out = []
    for m in members:
        if m.sim is None:
            continue
        if len(members) == 1:   # its held-out CI at the diagnosis's level, as judged
            point, lo, hi = m.shrinkage, m.ci_low, m.ci_high
        else:
            point, lo, hi = cells.shrinkage_ci(
                w.base_sse, cells.block_sse(w.frame, m.sim, w.frame.heldout), w.weights,
                w.heldout_blocks, level)
        out.append({"effect": m.effect, "heldout_shrinkage": point, "ci_low": lo,
                    "ci_high": hi, "level": level,
                    "passes": bool(np.isfinite(lo) and lo > 0
                                   and point >= settings.min_shrinkage)})
    return out


def heldout_judge(w: Window, choice: Choice, judged: list[Judged], proposal: tuple,
                  aliases: list[str], settings: Settings, progress: bool,
                  pool: list[Judged] | None = None) -> Judgement:
    """The held-out half judges what the scoring half proposed (``proposal``: the selection,
    its simulation and steps of :func:`forward_selection`). The first effect's group is the
    first effect and its aliases on the scoring half (the candidates that half cannot tell
    from it, ``aliases``): the group stands when a member's fit, made on the scoring half,
    shrinks the held-out J by at least ``min_shrinkage`` with a CI excluding zero (Bonferroni
    over the group, :func:`_member_tests`); when the held-out gap is within measurement noise,
    the selection-aware Monte Carlo p under the noise model (:mod:`glaudit.gap.nulltest`,
    ``p_selected``, times the group's size) must also be at most ``family_alpha``. The member
    that shrinks the held-out J most names the group; if it is not the first effect, the
    forward selection is redone from it on the scoring half. If no member stands, nothing is
    selected (the proposal and its held-out figures are recorded). Each further step's
    held-out shrinkage, with its CI, is reported (the selection is judged as a whole by the
    verdict's J_after). Selecting on the held-out half (``select_on`` ``heldout``), the half
    that judges is the one that selected, and the record says so. ``pool``: the candidates
    forward selection may add (all of ``judged`` unless the energy gate narrows them)."""
    selected, sim, steps = proposal
    base = {"selected_on": settings.select_on, "judged_on": "heldout",
            "proposed": list(selected)}
    if not selected:
        return Judgement({**base, "confirmed": None, "note": "nothing proposed"}, {}, w.sim0,
                         None)
    if settings.select_on == "heldout":
        return Judgement({**base, "confirmed": True,
                          "note": "ranked, selected and judged on the held-out half: its "
                                  "shrinkage is optimistic"}, selected, sim, choice.lead)
    members = [choice.lead] + [c for c in judged if c.effect in aliases]
    tests = _member_tests(w, members, settings)
    passing = [t for t in tests if t["passes"]]
    best = max(passing, key=lambda t: t["heldout_shrinkage"]) if passing else None
    lead = next(m for m in members if best is not None and m.effect == best["effect"]) \
        if best is not None else None
    test = ("held-out block bootstrap of each member of the first effect's group (CI above "
            f"zero at level {tests[0]['level'] if tests else settings.level:.4g}, at least "
            "min_shrinkage)")
    p, family = None, None
    if lead is not None and not w.gap_exceeds_noise:
        family = family_test(w, list(settings.effects), settings, progress)
        p = min(1.0, family.p_selected[lead.effect] * len(members))
        test += (" and, the held-out gap being within noise, the selection-aware Monte Carlo p "
                 f"under the noise model (times the group's size) at most "
                 f"{settings.family_alpha}")
        if p > settings.family_alpha:
            lead = None
    if lead is not None and lead is not choice.lead:
        selected, sim, steps = forward_selection(
            w, judged if pool is None else pool,
            Choice(dict(lead.values), lead.sim, lead, choice.support), settings, progress)
    record = {**base, "lead": choice.lead.effect, "group": [m.effect for m in members],
              "members": tests, "test": test, "p_selected": p,
              "named": None if lead is None else lead.effect,
              "steps": _step_rows(w, steps, settings) if lead is not None else [],
              "confirmed": lead is not None,
              "note": ("the held-out half does not confirm the first effect or its group: "
                       "nothing is selected" if lead is None else
                       "the held-out half confirms the first effect" if lead is choice.lead else
                       f"the held-out half confirms the group through {lead.effect}, which "
                       "names it (chosen among the group on the held-out half, Bonferroni)")}
    if lead is None:
        return Judgement(record, {}, w.sim0, None, family)
    return Judgement(record, selected, sim, lead, family)


# ----------------------------------------------------------------- stage 5, cross-fitted
def _proposed(d: "Direction") -> list[str]:
    """What one direction puts forward: its first effect, else the pair it left ambiguous."""
    return [d.choice.lead.effect] if d.choice.lead is not None else list(d.choice.ambiguous)


def crossfit_judge(fwd: "Direction", mirror: "Direction", settings: Settings,
                   progress: bool) -> Judgement:
    """The cross-fitted judge (``select_on`` ``crossfit``, :mod:`glaudit.gap.crossfit`). Each
    direction puts forward its first effect, or the pair it left ambiguous
    (:func:`_proposed`). The effects both put forward are weighed — or, when they put forward
    none in common, every one either does — by their cross-fitted shrinkage over the whole
    window (the window's held-out half predicted by the fit on its scoring half and the
    reverse), Bonferroni over the effects weighed. The best one is named when it passes (CI
    above zero, at least ``min_shrinkage``) and, of two or more, is ahead of the next by
    ``margin`` with the paired difference's CI above zero, or is its alias over the window
    (:func:`is_alias`: the window cannot tell them apart, the verdict names the group); two
    that pass and cannot be told apart otherwise are ``ambiguous``. When the whole window's
    gap is within measurement noise, the cross-fitted selection's Monte Carlo p under the
    noise model (:mod:`glaudit.gap.nulltest`, ``p_crossfit``, times the number weighed) must
    also be at most ``family_alpha``. The named effect's selection is the forward selection
    of the window's own scoring half from it, and the verdict's J_after is its held-out J as
    in the other engines. Each direction's own judgement is recorded (``directions``)."""
    w, fr = fwd.w, fwd.w.frame
    put = {"scoring": _proposed(fwd), "heldout": _proposed(mirror)}
    common = [e for e in put["scoring"] if e in put["heldout"]]
    weighed = common or list(dict.fromkeys(put["scoring"] + put["heldout"]))
    by_s = {c.effect: c for c in fwd.judged}
    by_h = {c.effect: c for c in mirror.judged}
    fits = {e: (by_s[e].sim, by_h[e].sim) for e in weighed
            if by_s[e].sim is not None and by_h[e].sim is not None}
    ww = CF.whole_window(fr, w.sim0, settings)
    exceeds = bool(ww.j_before > settings.none_factor * w.j_noise)
    level = 1.0 - (1.0 - settings.level) / max(len(fits), 1)
    rows, boots = CF.weigh(fr, ww, fits, level, settings.min_shrinkage)
    base = {"selected_on": "crossfit", "judged_on": "crossfit",
            "proposed_by": put, "proposed": [r["effect"] for r in rows],
            "directions": {"scoring": fwd.judgement.record,
                           "heldout": mirror.judgement.record},
            "whole_window_J_before": ww.j_before, "gap_exceeds_noise": exceeds,
            "tested": rows, "difference": None, "p_crossfit": None, "ambiguous": []}
    name, why = None, "nothing put forward by either direction"
    if rows:
        best = rows[0]
        name = best["effect"] if best["passes"] else None
        why = ("the cross-fitted shrinkage of the best effect put forward is below "
               "min_shrinkage or its CI includes zero") if name is None \
            else "passes the cross-fitted test"
    if name is not None and len(rows) > 1:
        second = rows[1]
        diff = CF.difference(boots, name, second["effect"],
                             best["crossfit_shrinkage"] - second["crossfit_shrinkage"], level)
        pair = alias_measures(fr, fits[name][0], fits[second["effect"]][0], w.sim0, w.j_noise)
        diff.update(pair, alias=is_alias(pair, settings))
        base["difference"] = diff
        ahead = diff["difference"] >= settings.margin and diff["ci_low"] > 0
        if not ahead and not diff["alias"] and second["passes"]:
            base["ambiguous"] = [name, second["effect"]]
            name, why = None, (f"ambiguous: {second['effect']} passes too, not within "
                               f"margin {settings.margin} with a paired CI above zero, and "
                               "not an alias over the window")
        elif not ahead and diff["alias"]:
            why += f"; {second['effect']} is its alias over the window (the verdict names both)"
        else:
            why += f"; ahead of {second['effect']}"
    family = fwd.judgement.family or mirror.judgement.family
    if name is not None and not exceeds:
        if family is None:
            family = family_test(w, list(settings.effects), settings, progress)
        p = min(1.0, family.p_crossfit[name] * len(rows))
        base["p_crossfit"] = p
        if p > settings.family_alpha:
            name, why = None, (f"the whole window's gap is within noise and the cross-fitted "
                               f"selection's Monte Carlo p ({p:.3g}) exceeds family_alpha")
    if name is None:
        return Judgement({**base, "named": None, "confirmed": False if rows else None,
                          "steps": [], "note": why,
                          "support": f"cross-fitted: nothing named ({why})"},
                         {}, w.sim0, None, family)
    lead = by_s[name]
    proposal = fwd.proposal
    if not proposal[0] or next(iter(proposal[0])) != name:
        proposal = forward_selection(w, fwd.pool, Choice(dict(lead.values), lead.sim, lead,
                                                         why), settings, progress)
    selected, sim, steps = proposal
    return Judgement({**base, "named": name, "confirmed": True,
                      "steps": _step_rows(w, steps, settings), "note": why,
                      "support": f"cross-fitted: {name} {why}"},
                     selected, sim, lead, family)


# ----------------------------------------------------------------- stage 6: verdict
def name_verdict(selected: dict, gap_ok: bool, j_after: float, j_noise: float,
                 explained: float, settings: Settings, at_bound: frozenset = frozenset(),
                 input_problems: tuple = ()) -> str:
    """``verdict.effect``: ``input_problem`` when an input's energy closure fails (the replay
    does not put in what the greenhouse logged: no model effect is named); else the first
    selected effect when what is left is within noise (J_after ≤ ``residual_factor`` ×
    J_noise) or the selection removes at least ``min_explained`` of the gap above noise,
    unless that effect is fitted at a bound of its physical range (``at_bound``: then
    ``unexplained``, the missing effect is beyond the library's reach); ``unexplained``
    otherwise; with nothing selected, ``none`` when the gap is within noise and
    ``unexplained`` when it is not."""
    if input_problems:
        return "input_problem"
    if not selected:
        return "unexplained" if gap_ok else "none"
    if j_after <= settings.residual_factor * j_noise or explained >= settings.min_explained:
        first = next(iter(selected))
        return "unexplained" if first in at_bound else first
    return "unexplained"


def beyond_bounds(selected: dict, channels: list[dict], other_half: dict | None = None
                  ) -> list[dict]:
    """The selected effects fitted at a bound: which bound, and which way the missing effect
    pushes (the default replay's bias per channel, simulated − logged). Under the cross-fit
    ``other_half`` holds each candidate's fit on the window's other half: an effect is beyond
    the library (``replicated``) only when that fit lies at the same bound, so that both
    halves ask for more than the physical range; one half's fit at a bound while the other's
    lies inside is noise in one half, not a missing effect. Without ``other_half`` (the
    engines that select on one half, or where the other half's fit failed) every bound
    counts."""
    bias = {c["channel"]: c["bias"] for c in channels if c.get("bias") is not None}
    said = ", ".join(f"{ch} {bias[ch]:+.3g} {u}" for ch, u in
                     (("t_air", "°C"), ("rh_air", "pp"), ("co2_air", "ppm")) if ch in bias)
    out = []
    for name, value in selected.items():
        e = E.get(name)
        bound = e.at_bound(value)
        if bound is None:
            continue
        high = bound == "high"
        limit = e.high if high else e.low
        other = None if other_half is None else other_half.get(name)
        replicated = other is None or e.at_bound(other) == bound
        entry = {"effect": name, "bound": bound, "magnitude": value, "limit": limit,
                 "units": e.units, "default_bias": bias}
        if other_half is not None:
            entry.update(other_half_magnitude=other, replicated=replicated)
        if replicated:
            entry["pushes"] = (f"the window asks for {name} {'above' if high else 'below'} "
                               f"{limit:g} {e.units}, beyond its physical range ({e.source}); "
                               f"the missing effect pushes the replay as a "
                               f"{'larger' if high else 'smaller'} {name} would (default "
                               f"replay minus log: {said}), and the library cannot reach it "
                               "within physical bounds")
        else:
            entry["pushes"] = (f"{name} is fitted at its {bound} bound ({limit:g} {e.units}) "
                               f"on one half only; the other half's fit, {other:.4g}, lies "
                               "inside the physical range, so the window does not ask for more "
                               "than the library can reach")
        out.append(entry)
    return out


def verdict(w: Window, gap_map: pd.DataFrame, selected: dict, j_after: float,
            identified: list[dict], ambiguous: list, settings: Settings,
            channels: list[dict], problems: list[str], other_half: dict | None = None
            ) -> Verdict:
    """The verdict of the selection (:func:`name_verdict`), where the gap lies, how far the
    held-out gap shrinks, what the window cannot tell apart, the selected effects at a bound
    (:func:`beyond_bounds`; ``other_half``: each candidate's fit on the other half, under the
    cross-fit) and the inputs whose energy closure fails (``problems``: the default replay's,
    or under the energy gate the selection's, :func:`glaudit.gap.energy.selection_problems`)."""
    j_before, j_noise = w.j_before, w.j_noise
    explained = (j_before - j_after) / (j_before - j_noise) if j_before > j_noise else 0.0
    bounded = beyond_bounds(selected, channels, other_half)
    return Verdict(name_verdict(selected, w.gap_exceeds_noise, j_after, j_noise, explained,
                                settings, frozenset(b["effect"] for b in bounded
                                                    if b.get("replicated", True)),
                                tuple(problems)),
                   cells.where(gap_map), 1.0 - j_after / j_before if j_before > 0 else 0.0,
                   explained, ambiguous, [a["effect"] for a in identified if a["alias"]],
                   bounded, problems)


# ----------------------------------------------------------------- the record
def candidate_rows(w: Window, judged: list[Judged], family, settings: Settings
                   ) -> list[Candidate]:
    """One :class:`Candidate` per judged fit, with its three best held-out cells."""
    out = []
    for rank, c in enumerate(judged, 1):
        e = E.get(c.effect)
        best_cells = []
        if c.sim is not None:
            cs = cell_shrinkage(w.frame, w.sim0, c.sim, w.weights, settings.level)
            cs = cs[cs["regime"] != cells.ALL].sort_values("shrinkage", ascending=False).head(3)
            best_cells = cs[["channel", "regime", "shrinkage", "ci_low", "ci_high"]].to_dict(
                "records")
        out.append(Candidate(rank, c.effect, e.units, c.values.get(c.effect), e.default,
                             c.heldout_J, c.shrinkage, c.ci_low, c.ci_high, c.similarity,
                             c.supported, c.family_p,
                             None if family is None else family.shrinkage[c.effect],
                             c.evaluations, c.failures, best_cells,
                             e.at_bound(c.values.get(c.effect)),
                             w.selection.name, c.rank_shrinkage, c.rank_ci_low,
                             c.ci_high if c.sel_ci_high is None else c.sel_ci_high))
    return out


def _noise_record(w: Window, family, settings: Settings) -> dict:
    return {"sd": w.noise, "J_noise": w.j_noise, "gap_exceeds_noise": w.gap_exceeds_noise,
            "family_test": None if family is None else {
                "method": ("max-T over the candidates under the AR(1) noise model "
                           "(glaudit.gap.nulltest)" if settings.select_on == "heldout" else
                           "selection-aware Monte Carlo under the AR(1) noise model "
                           "(glaudit.gap.nulltest, p_selected in judge; the max-T p of each "
                           "candidate in candidates)"),
                "alpha": settings.family_alpha, "draws": family.draws, "phi": family.phi,
                "critical_shrinkage": family.critical}}


def _shrinkage_record(w: Window, sim: dict, settings: Settings) -> dict:
    before = cells.objective(w.frame, w.sim0, "heldout")
    after = cells.objective(w.frame, sim, "heldout")
    rows = cell_shrinkage(w.frame, w.sim0, sim, w.weights, settings.level)
    return {"channels": [{"channel": c, "rmse_before": before[f"rmse_{c.split('_')[0]}"],
                          "rmse_after": after[f"rmse_{c.split('_')[0]}"]}
                         for c in cells.J_CHANNELS],
            "cells": rows.to_dict("records")}


def _settings_record(settings: Settings) -> dict:
    return {**asdict(settings), "effects": list(settings.effects),
            "noise_model": "AR(1), see glaudit.gap.noise",
            "objective": f"{physics.J_FORMULA}, hourly",
            "halves": "scoring: hours before split_time; held out: the rest",
            "selection": {
                "scoring": "candidates ranked and selected on the scoring half; the held-out "
                           "half only judges",
                "heldout": "candidates ranked, selected and judged on the held-out half",
                "crossfit": "candidates ranked and selected on each half in turn; the effect "
                            "put forward judged on the whole window, each half predicted by "
                            "the fit on the other (judge.tested)"}[settings.select_on]}


def inputs_record(w: Window) -> dict:
    """The replay's inputs; under grounded inputs also the baseline, the same window replayed
    with gl-gym's inputs and default GreenLight: its held-out J, bias per channel and energy
    closure (what grounding the inputs changes before any effect)."""
    ctx, meta = w.ctx, w.base.meta
    inputs = ctx.meta.get("inputs") or {}
    out = {"mode": grounding.mode(ctx), "lamp_power_W_m2": meta.get("lamp_power_W_m2"),
           "lamp_power_basis": inputs.get("lamp_power_basis", "gl-gym"),
           "lamp_power_source": inputs.get("lamp_power_source", ""),
           "grow_pipe_prescribed": meta.get("grow_pipe_prescribed", False),
           "lamp_power_daily": inputs.get("lamp_power_daily", {}),
           "lamp_type": inputs.get("lamp_type"),
           "lamp_type_source": inputs.get("lamp_type_source", "gl-gym"),
           "heat_basis": inputs.get("heat_basis", ""),
           "pipe_length": inputs.get("pipe_length"),
           "pipe_length_basis": inputs.get("pipe_length_basis", "gl-gym"),
           "heating_closure_steps": inputs.get("heating_closure_steps", []),
           "measured_effects": list(grounding.measured_effects(ctx)),
           "boiler_mode": meta.get("boiler_mode"), "baseline": None}
    if out["mode"] != "grounded":
        return out
    plain = ctx.with_meta(inputs={**inputs, "mode": "gl-gym"})
    res = evaluate(plain, fingerprint(plain), {})
    if not res.ok:
        out["baseline"] = {"mode": "gl-gym", "error": res.error}
        return out
    sim = cells.simulated(res.hourly)
    rows = cells.decomposition(w.frame, sim, w.frame.rows("all"))
    out["baseline"] = {"mode": "gl-gym",
                       "heldout_J": cells.objective(w.frame, sim, "heldout")["J"],
                       "bias": {r["channel"]: r["bias"] for r in rows.to_dict("records")},
                       "energy_closure": energy_closure(plain, res)}
    return out


def _gate_record(d: "Direction", selected: dict, problems: list[str]) -> dict:
    """The energy gate of the window's own direction for ``diagnosis.json``, with what the
    selection's closure fails (``selection_fails``)."""
    if d.gate is None:
        return {"applied": False, "note": "the window logs no daily energy: no gate"}
    return {"applied": True, **d.gate.record(), "selection": list(selected),
            "selection_fails": list(problems)}


# ----------------------------------------------------------------- the diagnosis
@dataclass
class Direction:
    """Stages 2–5 of one window in one direction: selected on its scoring half, judged on its
    held-out half (the window's own halves, or swapped when cross-fitting)."""

    w: Window
    judged: list
    family: nulltest.MaxT | None
    choice: Choice
    proposal: tuple
    identified: list
    judgement: Judgement
    gate: energy.Gate | None   # the energy gate (None: off, or no energy logged)
    leads: list                # the candidates that may lead the selection and its group
    pool: list                 # the candidates forward selection may add


def propose_and_judge(ctx: Context, settings: Settings, progress: bool, source=None
                      ) -> Direction:
    """Candidates, first choice, forward selection, identifiability and the held-out judge of
    one window, selecting on its scoring half (``settings.select_on`` ``scoring`` or
    ``heldout``). Under the energy gate (``settings.energy_gate``) only the candidates it
    lets lead are weighed for the first effect and its group, and only those it lets join
    are added (:mod:`glaudit.gap.energy`)."""
    w = prepare(ctx, settings, source)
    judged, family = fit_candidates(w, list(settings.effects), settings, progress)
    g = energy.gate(w.ctx, w.fp, judged, settings.n_jobs, progress) \
        if settings.energy_gate else None
    leads = judged if g is None else [c for c in judged if c.effect in g.lead]
    pool = judged if g is None else [c for c in judged if c.effect in g.join]
    choice = first_choice(w, leads, settings, progress) if leads else \
        Choice({}, w.sim0, None, NO_ENERGY)
    proposal = forward_selection(w, pool, choice, settings, progress)
    identified = (identifiability(w, choice.lead, leads, set(proposal[0]), settings,
                                  choice.known if choice.lead is leads[0] else None)
                  if choice.lead is not None else [])
    judgement = heldout_judge(w, choice, leads, proposal,
                              [a["effect"] for a in identified if a["alias"]], settings,
                              progress, pool)
    return Direction(w, judged, family, choice, proposal, identified, judgement, g, leads, pool)


def diagnose(ctx: Context, settings: Settings = Settings(), *, progress: bool = True,
             source=None) -> Diagnosis:
    """Diagnose one context (see the module doc): where, which, how far."""
    chosen = E.names(list(settings.effects) or "all")
    measured = grounding.measured_effects(ctx)  # the log measured them: inputs, not effects
    chosen = [n for n in chosen if n not in measured]
    settings = replace(settings, effects=tuple(chosen))
    if settings.select_on == "crossfit":
        inner = replace(settings, select_on="scoring")
        d = propose_and_judge(ctx, inner, progress, source)
        mirror = propose_and_judge(ctx.with_meta(halves=cells.MIRRORED), inner, progress,
                                   source)
        judgement = crossfit_judge(d, mirror, inner, progress)
        other_half = {c.effect: c.values.get(c.effect) for c in mirror.judged}
    else:
        inner = settings
        d = propose_and_judge(ctx, settings, progress, source)
        judgement = d.judgement
        other_half = None
    w, judged, family, choice, leads = d.w, d.judged, d.family, d.choice, d.leads
    fr = w.frame
    selected, sim, lead = judgement.selected, judgement.sim, judgement.lead
    identified = d.identified
    if lead is None:
        identified = []
    elif lead is not choice.lead:
        identified = identifiability(w, lead, leads, set(selected), inner)
    if judgement.family is not None:
        family = judgement.family
        for c in judged:
            c.family_p = family.p[c.effect]
    for c in judged:
        c.supported = c.effect in selected
    support = choice.support
    ambiguous = choice.ambiguous
    if settings.select_on == "crossfit":
        support, ambiguous = judgement.record["support"], judgement.record["ambiguous"]
    elif d.proposal[0] and not selected:
        support = (f"proposed by the scoring half ({support}), not confirmed by the held-out "
                   "half (judge.confirmed false)")
    j_after = cells.objective(fr, sim, "heldout")["J"]
    channels = cells.decomposition(fr, w.sim0, fr.rows("all")).to_dict("records")
    tracking = input_tracking(ctx, w.base)
    problems = input_problems(tracking)
    if settings.energy_gate:
        problems = energy.selection_problems(w.ctx, w.fp, selected, d.gate, problems)
    gap_map = cells.cell_table(fr, w.sim0, fr.rows("all"), n_boot=settings.n_boot,
                               seed=settings.seed, level=settings.level)
    return Diagnosis(
        context=ctx.id,
        window={"start": str(fr.time[0]), "end": str(fr.time[-1]),
                "split_time": str(ctx.split_time), "hours": len(fr.time)},
        inputs=inputs_record(w),
        gap_map=gap_map.to_dict("records"),
        channels=channels,
        input_tracking=tracking,
        noise=_noise_record(w, family, settings),
        candidates=candidate_rows(w, judged, family, inner),
        selected=[Selected(k, v, E.get(k).units, E.get(k).at_bound(v))
                  for k, v in selected.items()],
        support=support, tie_break=choice.tie,
        verdict=verdict(w, gap_map, selected, j_after, identified, ambiguous, inner,
                        channels, problems, other_half),
        identifiability=identified,
        heldout_J={"before": w.j_before, "after": j_after},
        shrinkage=_shrinkage_record(w, sim, settings),
        settings=_settings_record(settings),
        solver_failures=int(sum(c.failures for c in judged)),
        judge=judgement.record,
        energy_gate=_gate_record(d, selected, problems) if settings.energy_gate else None,
        **provenance.record())
