"""Discovery of a term outside the effect library: the sixth stage of a diagnosis.

When what the selected effects leave of the held-out gap still exceeds measurement noise, the
library lacks something. This stage asks which *missing source* in the air's balances would let
the replay follow the log, and what drives it:

1. **Dictionary.** Physical drivers on the replay's 5-min grid (:data:`DRIVERS`), from the
   logged climate and actions, the weather the model reads and the replay's own inputs: lamp
   electrical power, solar radiation, T_air − T_out, wind·(T_air − T_out), vent opening·ΔT,
   screen closure·ΔT, heating pipe − air (and grow pipe − air where logged), T_air − T_sky, VPD,
   CO2 inside − outside, night, and a constant.
2. **Responses.** Each driver, standardised, is put into each balance the log observes as an
   extra source (:data:`glaudit.integrate.SOURCES`: heat into the air in W m⁻², water vapour in
   kg m⁻² s⁻¹, CO2 in mg m⁻² s⁻¹) at a small unit flux (:data:`UNIT_FLUX`), and the window is
   replayed on top of the selected effects. The change of the hourly T, RH and CO2 is that
   term's response (linear for fluxes this small). A missing source is then a combination of
   responses: fitting one is the unknown-input estimate of the missing flux, regularised by the
   dictionary (a flux the drivers cannot express is not estimated).
3. **Sparse fit on each half.** The residual (log − replay), each channel over its
   measurement-noise sd (:mod:`glaudit.gap.noise`, as the diagnosis estimates it), is
   regressed on the responses over one half's valid hours by scikit-learn's ``LassoCV``
   (columns scaled to unit norm, no intercept: the constant is a driver), with folds of whole
   6-hour bootstrap blocks; the sparsest model within one standard error of the best
   cross-validated error is taken (``alpha_rule``; the best-error penalty, tried on the tuning
   windows, kept more spurious terms and found fewer true ones), at most ``max_terms`` terms.
   The kept terms are refitted by least squares, and their coefficients' 95 % intervals come
   from a block bootstrap of that refit (``n_boot`` draws); while an interval holds zero the
   weakest term (the largest share of draws across zero) is dropped and the rest refitted, one
   at a time, so that of two collinear terms whose intervals both hold zero the clear one is
   kept. Each half also puts forward its strongest single term (the lasso path's first
   entrant, the response most correlated with the residual), which the one-standard-error rule
   leaves out where the folds disagree. The selected effects' magnitudes are refitted with the terms
   (their responses, per step of their fitting coordinate, enter as unpenalised columns: the
   lasso runs on what they cannot explain, the Frisch-Waugh-Lovell step), so that a library
   effect that stood in for the missing term can give way to it (``selected_refit``; clipped
   to the effect's physical range).
4. **Judge where the fit did not look** (``judge``). ``crossfit`` (the default): the fit runs
   on the scoring half and, apart, on the held-out half; every hour of the window is predicted
   by the terms fitted on the *other* half (nonlinear: the real model replayed with the fitted
   sources), and weighed against the library alone refitted on that same other half (the
   selected effects' magnitudes by least squares, no term), so that both arms have seen the
   same hours. The cross-fitted shrinkage 1 − J_terms / J_library, J over the whole window,
   has a block-bootstrap CI. A library effect that absorbed the missing term on the half it
   was fitted on but fails on the other half is then caught on both halves, and the judge has
   twice the hours. Every set put forward is weighed (``weighed``, with who proposed it), the
   best is named, and its CI is taken at a level corrected for the number of sets weighed. Its
   terms are refitted on the whole window with their bootstrap CIs and named in the order of
   their out-of-fold contribution (``contribution``: the shrinkage lost when the set is
   weighed without the term), largest first; ``kept_on`` says on which halves' lasso each was
   kept. ``heldout`` (the stage before): fitted on the scoring half only and judged on the
   held-out half against the selection as the diagnosis fitted it. A term set is *found*
   when the CI excludes zero and the shrinkage is at least ``min_shrinkage``; otherwise the
   stage says that nothing was found, and why.

Whether a term set is found is decided only on hours its fit did not see. A discovered term is
a hypothesis about the missing physics, with its driver, units and size; it is not a named
library effect, and the verdict of
stages 1–5 is left as it is. The stage is kept apart from the engine (``glaudit.gap.diagnose``),
so that a cached diagnosis stays valid when this stage changes (its records are cached apart).
"""
from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, fields

import numpy as np
import pandas as pd

from glaudit import greenlight as GL
from glaudit import integrate, physics
from glaudit import replay as R
from glaudit.data import grounding
from glaudit.data.contract import Context
from glaudit.errors import ConfigError
from glaudit.gap import cells
from glaudit.gap import crossfit as CF
from glaudit.gap import effects as E
from glaudit.gap.fitting import split_effects
from glaudit.gap.settings import Settings
from glaudit.gap.window import prepare

#: (name, units, description) of every driver; see :func:`drivers`.
DRIVERS = (
    ("constant", "-", "a constant"),
    ("night", "-", f"1 at night (radiation at most {physics.DAY_RADIATION:g} W m-2), else 0"),
    ("radiation", "W m-2", "outside global radiation"),
    ("lamp_power", "W m-2", "lamp electrical power (logged lamp output x the lamp capacity)"),
    ("dT_out", "K", "T_air - T_out (logged air temperature)"),
    ("wind_dT", "m s-1 K", "wind speed x (T_air - T_out)"),
    ("vent_dT", "K", "vent opening (0-1) x (T_air - T_out)"),
    ("screen_dT", "K", "thermal-screen closure (0-1) x (T_air - T_out)"),
    ("pipe_dT", "K", "heating pipe - air (logged pipe temperature)"),
    ("grow_pipe_dT", "K", "grow pipe - air (logged grow-pipe temperature)"),
    ("sky_dT", "K", "T_air - T_sky"),
    ("vpd", "kPa", "vapour-pressure deficit of the logged air"),
    ("co2_diff", "ppm", "CO2 inside - outside"),
)
DRIVER_UNITS = {n: u for n, u, _ in DRIVERS}
DRIVER_DESCRIPTIONS = {n: text for n, _, text in DRIVERS}
#: The balances a source enters, in :data:`glaudit.integrate.SOURCES` order, with their units.
BALANCES = (("heat", "W m-2"), ("vapour", "kg m-2 s-1"), ("co2", "mg m-2 s-1"))
#: Flux of a standardised driver's source when its response is measured (small, so that the
#: response is linear: 10 W m-2 moves T_air by about 0.7 °C on a winter window).
UNIT_FLUX = {"heat": 10.0, "vapour": 1e-5, "co2": 0.1}
#: Where the stage's terms are judged (:attr:`DiscoverySettings.judge`).
JUDGES = ("crossfit", "heldout")
JUDGED = {"crossfit": "cross-fitted", "heldout": "held-out"}
METHODS = {
    "crossfit": "lasso (1-SE, block folds) on replayed responses to driver sources, fitted on "
                "each half; judged out of fold over the whole window (each half by the terms "
                "fitted on the other); terms: those kept on either half, refitted on the whole "
                "window with block-bootstrap CIs (glaudit.gap.discover)",
    "heldout": "lasso (1-SE, block folds) on replayed responses to driver sources, scoring "
               "half; least-squares refit, block-bootstrap CIs; judged on the held-out half by "
               "a replay with the fitted sources (glaudit.gap.discover)"}


@dataclass(frozen=True)
class DiscoverySettings:
    """The stage's choices (fixed on the driver twins' tuning windows before their report)."""

    max_terms: int = 3
    n_folds: int = 4
    alpha_rule: str = "1se"     # "1se": the sparsest within 1 SE of the best; "min": the best
    n_boot: int = 300
    min_shrinkage: float = 0.05
    level: float = 0.95
    seed: int = 0
    judge: str = "crossfit"     # "crossfit": fitted on each half, each judged on the other;
    #                             "heldout": fitted on the scoring half, judged on the held-out

    def __post_init__(self):
        if self.judge not in JUDGES:
            raise ConfigError(f"DiscoverySettings.judge must be one of {JUDGES}, "
                              f"not {self.judge!r}")


# ------------------------------------------------------------------------ the dictionary
def drivers(ctx: Context, states: pd.DataFrame) -> pd.DataFrame:
    """The dictionary on the replay's 5-min grid: one column per :data:`DRIVERS` entry that the
    window can compute and that varies, or is the constant (units in :data:`DRIVER_UNITS`).
    Indoor air enters through the replay's 5-min ``states`` (:attr:`glaudit.replay.
    ReplayResult.states`), never through the log: a driver made of the logged air would carry
    the log's own noise and residual into the regression and "explain" them."""
    d = R.weather_matrix(ctx)
    grid = pd.DatetimeIndex(ctx.weather["time"])
    p = GL.parameter_vector(grounding.parameters(ctx))
    u = R.control_inputs(ctx, p)
    t_air = states["t_air"].to_numpy(float)
    dt_out = t_air - d[:, 1]
    cols = {"constant": np.ones(len(d)),
            "night": (d[:, 0] <= physics.DAY_RADIATION).astype(float),
            "radiation": d[:, 0],
            "lamp_power": u["lamp"].to_numpy(float) * float(p[GL.ix.thetaLampMax]),
            "dT_out": dt_out, "wind_dT": d[:, 4] * dt_out,
            "vent_dT": u["vent"].to_numpy(float) * dt_out,
            "screen_dT": u["thscr"].to_numpy(float) * dt_out}
    act = ctx.actions.set_index("time").sort_index().reindex(grid, method="ffill").bfill()
    for name, column in (("pipe_dT", "t_pipe"), ("grow_pipe_dT", "t_pipe_grow")):
        if column in act and act[column].notna().any():
            cols[name] = act[column].interpolate(limit_direction="both").to_numpy(float) - t_air
    cols["sky_dT"] = t_air - d[:, 5]
    cols["vpd"] = physics.vpd_kpa(t_air, states["rh_air"].to_numpy(float))
    cols["co2_diff"] = states["co2_air"].to_numpy(float) - physics.mg_to_ppm(d[:, 1], d[:, 3])
    out = pd.DataFrame(cols, index=grid)
    keep = [c for c in out if c == "constant" or
            (np.isfinite(out[c]).all() and float(np.std(out[c])) > 1e-9)]
    return out[keep]


# ------------------------------------------------------------------------ simulations
def _replay(ctx: Context, selected: dict, source: np.ndarray | None) -> R.ReplayResult:
    """The replay with the selected effects and an (N, 3) source."""
    model, sensor = split_effects(selected)
    scenario = E.scenario(model)
    if source is not None:
        scenario.sources = [lambda d, s=source: s]
    res = R.replay(ctx, scenario=scenario)
    if res.ok and sensor:
        res = R.observe(res, ctx, E.scenario(sensor).observe)
    return res


def _channels(res: R.ReplayResult) -> dict | None:
    return cells.simulated(res.hourly) if res.ok else None


def _stack(fr: cells.Frame, values: dict, rows: np.ndarray, sd: dict) -> np.ndarray:
    """The J channels' values over ``rows`` (each valid), each over its measurement-noise sd
    ``sd`` (so that every channel's noise weighs alike in the least squares), end to end."""
    return np.concatenate([values[c][rows & fr.valid[c]] / sd[c] for c in cells.J_CHANNELS])


def _stack_blocks(fr: cells.Frame, rows: np.ndarray) -> np.ndarray:
    return np.concatenate([fr.block[rows & fr.valid[c]] for c in cells.J_CHANNELS])


def _design(fr: cells.Frame, resid: dict, columns: list, rows: np.ndarray,
            sd: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stacked least-squares problem on ``rows``: the residual ``y``, the matrix whose
    columns are the stacked ``columns`` (each a channel -> hourly response mapping) and each
    row's block, kept where ``y`` and every column are finite."""
    y = _stack(fr, resid, rows, sd)
    groups = _stack_blocks(fr, rows)
    A = (np.column_stack([_stack(fr, d, rows, sd) for d in columns]) if columns
         else np.zeros((len(y), 0)))
    ok = np.isfinite(y) & np.isfinite(A).all(axis=1)
    return y[ok], A[ok], groups[ok]


# ------------------------------------------------------------------------ the fit
def _one_se_alpha(model) -> float:
    """The largest alpha whose cross-validated error is within one standard error of the
    smallest (the sparsest model the data cannot tell from the best)."""
    mse = model.mse_path_.mean(axis=1)
    se = model.mse_path_.std(axis=1, ddof=1) / np.sqrt(model.mse_path_.shape[1])
    best = int(np.argmin(mse))
    ok = np.flatnonzero(mse <= mse[best] + se[best])
    return float(model.alphas_[ok].max())


def sparse_terms(X: np.ndarray, y: np.ndarray, groups: np.ndarray,
                 settings: DiscoverySettings) -> list[int]:
    """Columns of ``X`` kept by the one-standard-error lasso (block folds), largest first,
    at most ``max_terms``."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.linear_model import Lasso, LassoCV
    from sklearn.model_selection import GroupKFold

    norms = np.linalg.norm(X, axis=0)
    usable = norms > 0
    if not usable.any() or len(np.unique(groups)) < 2:
        return []
    Xs = X[:, usable] / norms[usable]
    folds = min(settings.n_folds, len(np.unique(groups)))
    cv = list(GroupKFold(n_splits=folds).split(Xs, y, groups))
    with warnings.catch_warnings():
        # the smallest alphas of the path (nearly unpenalised, collinear columns) may stop short
        # of the tolerance; they are never the one-standard-error choice
        warnings.simplefilter("ignore", ConvergenceWarning)
        path = LassoCV(fit_intercept=False, cv=cv, alphas=60, max_iter=20000).fit(Xs, y)
        alpha = _one_se_alpha(path) if settings.alpha_rule == "1se" else float(path.alpha_)
        coef = Lasso(alpha=alpha, fit_intercept=False,
                     max_iter=20000).fit(Xs, y).coef_
    index = np.flatnonzero(usable)
    order = [int(index[k]) for k in np.argsort(-np.abs(coef)) if abs(coef[k]) > 0]
    return order[:settings.max_terms]


def first_entrant(X: np.ndarray, y: np.ndarray) -> int | None:
    """The column of ``X`` that enters the lasso path first (columns scaled to unit norm: the
    one most correlated with ``y``), the strongest single term; None when no column varies."""
    norms = np.linalg.norm(X, axis=0)
    if not (norms > 0).any():
        return None
    score = np.abs(X.T @ y) / np.where(norms > 0, norms, np.inf)
    return int(np.argmax(score))


def _residualise(A: np.ndarray, N: np.ndarray) -> np.ndarray:
    """``A`` with its least-squares projection on the columns of ``N`` removed (the
    Frisch-Waugh-Lovell step: a lasso on the result leaves ``N``'s coefficients unpenalised)."""
    if N.shape[1] == 0:
        return A
    return A - N @ np.linalg.lstsq(N, A, rcond=None)[0]


def refit(X: np.ndarray, N: np.ndarray, y: np.ndarray, groups: np.ndarray, keep: list[int],
          settings: DiscoverySettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares coefficients of the kept columns of ``X`` together with the nuisance
    columns ``N``: (terms' coefficients, their block-bootstrap draws (``n_boot`` × terms), the
    nuisance coefficients)."""
    A = np.column_stack([X[:, keep], N])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    blocks = np.unique(groups)
    rng = np.random.default_rng(settings.seed)
    draws = []
    for _ in range(settings.n_boot):
        pick = rng.choice(blocks, size=len(blocks), replace=True)
        rows = np.concatenate([np.flatnonzero(groups == b) for b in pick])
        draws.append(np.linalg.lstsq(A[rows], y[rows], rcond=None)[0][:len(keep)])
    return coef[:len(keep)], np.array(draws), coef[len(keep):]


#: Step of a selected effect's probe in its fitting coordinate (0-1 over its range).
PROBE_STEP = 0.05


def _magnitude(name: str, z: float) -> float:
    """The magnitude of effect ``name`` at fitting coordinate ``z``, inside its range (the
    round trip through the coordinate can land a last bit outside a bound)."""
    e = E.get(name)
    return float(np.clip(e.from_unit(z), e.low, e.high))


def _probes(ctx, selected: dict, base: dict) -> list[tuple[str, float, dict]]:
    """Each selected effect's response per unit of its fitting coordinate: (effect, its
    coordinate, channel -> change of the hourly channel per unit), so that the fit may move the
    selection while it adds terms."""
    out = []
    for name, value in selected.items():
        z = E.get(name).to_unit(value)
        dz = -PROBE_STEP if z > 0.5 else PROBE_STEP
        sim = _channels(_replay(ctx, {**selected, name: _magnitude(name, z + dz)}, None))
        if sim is not None:
            out.append((name, z, {c: (sim[c] - base[c]) / dz for c in cells.J_CHANNELS}))
    return out


@dataclass
class _Fit:
    """The terms kept on one set of rows: their columns (indices into the responses), the
    least-squares coefficients (per unit flux of the standardised driver), their bootstrap
    draws and the selected effects' coordinate shifts; ``keep`` is empty when nothing is kept,
    and ``note`` says why. ``first``: the strongest single term on those rows (the lasso path's
    first entrant), when the lasso ran."""

    keep: list
    beta: np.ndarray
    draws: np.ndarray
    gamma: np.ndarray
    note: str = ""
    first: int | None = None


def prune(X: np.ndarray, N: np.ndarray, y: np.ndarray, groups: np.ndarray, keep: list[int],
          settings: DiscoverySettings) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
    """The columns ``keep`` of ``X`` refitted with the nuisance ``N`` (:func:`refit`), and while
    a term's bootstrap interval at ``settings.level`` holds zero, the weakest (the largest share
    of draws across zero) dropped and the rest refitted, one at a time: of two collinear terms
    both intervals may hold zero while either alone is clear. Returns (kept columns, their
    coefficients, bootstrap draws, nuisance coefficients); no column when none is clear."""
    q = (1 - settings.level) / 2
    keep = list(keep)
    while keep:
        beta, draws, gamma = refit(X, N, y, groups, keep, settings)
        lo, hi = np.quantile(draws, [q, 1 - q], axis=0)
        weak = [k for k in range(len(keep)) if lo[k] <= 0 <= hi[k]]
        if not weak:
            return keep, beta, draws, gamma
        across = [min(np.mean(draws[:, k] <= 0), np.mean(draws[:, k] >= 0)) for k in weak]
        del keep[weak[int(np.argmax(across))]]
    return [], np.zeros(0), np.zeros((0, 0)), np.zeros(0)


def _fit_terms(fr, resid: dict, responses: list, probes: list, rows: np.ndarray, sd: dict,
               settings: DiscoverySettings, keep: list | None = None) -> _Fit:
    """The sparse fit on ``rows`` (the lasso chooses the columns unless ``keep`` is given, and
    then the strongest single term is noted too), its least-squares refit with the selected
    effects, and the pruning of terms whose bootstrap interval holds zero (:func:`prune`)."""
    y, A, groups = _design(fr, resid, list(responses) + [d for _, _, d in probes], rows, sd)
    X, N = A[:, :len(responses)], A[:, len(responses):]
    first = None
    if keep is None:
        keep = []
        if X.shape[1]:
            Xr, yr = _residualise(X, N), _residualise(y[:, None], N)[:, 0]
            keep, first = sparse_terms(Xr, yr, groups, settings), first_entrant(Xr, yr)
    empty = _Fit([], np.zeros(0), np.zeros((0, 0)), np.zeros(0), first=first)
    if not keep:
        empty.note = ("nothing found: no driver's source explains the residual better than "
                      "none under cross-validation")
        return empty
    kept, beta, draws, gamma = prune(X, N, y, groups, keep, settings)
    if not kept:
        empty.note = ("nothing found: the terms the lasso kept have bootstrap intervals "
                      "that hold zero")
        return empty
    return _Fit(kept, beta, draws, gamma, first=first)


def _library_refit(fr, resid: dict, probes: list, rows: np.ndarray, sd: dict) -> np.ndarray:
    """The selected effects' coordinate shifts fitted on ``rows`` alone, without any term (the
    least squares on their responses): the library's own best on those rows."""
    if not probes:
        return np.zeros(0)
    return _coefficients(fr, resid, [], probes, rows, sd, []).gamma


def _refitted(selected: dict, probes: list, gamma: np.ndarray) -> dict:
    out = dict(selected)
    for (name, z, _), g in zip(probes, gamma):
        out[name] = _magnitude(name, z + float(g))
    return out


def _source(fit: _Fit, labels: list, X5: pd.DataFrame, scale: dict) -> np.ndarray:
    """The (N, 3) source of a fit's terms on the 5-min grid, in each balance's units."""
    source = np.zeros((len(X5), integrate.NS))
    for j, b in zip(fit.keep, fit.beta):
        bi, balance, name = labels[j]
        source[:, bi] += b * UNIT_FLUX[balance] / scale[name] * X5[name].to_numpy()
    return source


def _candidates(fits: list[_Fit], halves: tuple) -> list[tuple[list[int], str]]:
    """The term sets the halves put forward, each once: each half's kept columns (in the order
    of the halves), then each half's strongest single term (the lasso path's first entrant,
    which the one-standard-error rule may leave out where the folds disagree); with who
    proposed each."""
    out, seen = [], []
    for f, half in zip(fits, halves):
        if f.keep and f.keep not in seen:
            seen.append(list(f.keep))
            out.append((list(f.keep), f"lasso on the {half} half"))
    for f, half in zip(fits, halves):
        if f.first is not None and [f.first] not in seen:
            seen.append([f.first])
            out.append(([f.first], f"strongest single term on the {half} half"))
    return out


def _coefficients(fr, resid: dict, responses: list, probes: list, rows: np.ndarray, sd: dict,
                  keep: list) -> _Fit:
    """The least-squares coefficients of the columns ``keep`` with the selected effects' shifts
    on ``rows`` (no lasso, no pruning, no bootstrap: a term set's fit on one half, to be judged
    on the other)."""
    y, A, _ = _design(fr, resid, [responses[j] for j in keep] + [d for _, _, d in probes],
                      rows, sd)
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    return _Fit(list(keep), coef[:len(keep)], np.zeros((0, len(keep))), coef[len(keep):])


# ------------------------------------------------------------------------ the window's problem
@dataclass
class _Problem:
    """What every fit and judgement on one window shares: the prepared window (frame, noise),
    the selection and its replay (``base``: hourly channels), the drivers on the 5-min grid
    (``X5``) with their rms ``scale``, each term's response (``responses``, ``labels``:
    (balance index, balance, driver)), the selected effects' probes and the residual."""

    ctx: Context
    w: object
    selected: dict
    base_run: object
    base: dict
    X5: pd.DataFrame
    scale: dict
    responses: list
    labels: list
    probes: list
    resid: dict

    @property
    def frame(self):
        return self.w.frame


def _problem(ctx: Context, selected: dict, engine: Settings,
             only: list | None = None) -> _Problem | None:
    """The problem of one window on top of ``selected``, with a response for every (balance,
    driver) term, or for the terms in ``only`` ((balance, driver) pairs) in that order; None
    when the replay with the selection fails."""
    w = prepare(ctx, engine)
    base_run = _replay(ctx, selected, None)
    base = _channels(base_run)
    if base is None:
        return None
    X5 = drivers(ctx, base_run.states)
    names = list(X5.columns)
    scale = {n: float(np.sqrt(np.mean(X5[n].to_numpy() ** 2))) or 1.0 for n in names}
    index = {b: k for k, (b, _) in enumerate(BALANCES)}
    pairs = ([(b, n) for b, _ in BALANCES for n in names] if only is None
             else [(b, n) for b, n in only if n in scale])
    responses, labels = [], []
    for balance, name in pairs:
        b = index[balance]
        src = np.zeros((len(X5), integrate.NS))
        src[:, b] = UNIT_FLUX[balance] * X5[name].to_numpy() / scale[name]
        sim = _channels(_replay(ctx, selected, src))
        if sim is not None:
            responses.append({c: sim[c] - base[c] for c in cells.J_CHANNELS})
            labels.append((b, balance, name))
    probes = _probes(ctx, selected, base)
    resid = {c: w.frame.obs[c] - base[c] for c in cells.J_CHANNELS}
    return _Problem(ctx, w, selected, base_run, base, X5, scale, responses, labels, probes, resid)


def _library(p: _Problem, half: str) -> dict | None:
    """The hourly channels of the selection alone, its magnitudes refitted on ``half`` (what a
    term set is weighed against in the cross-fit); None when that replay fails."""
    if not p.probes:
        return p.base
    gamma = _library_refit(p.frame, p.resid, p.probes, p.frame.rows(half), p.w.noise)
    return _channels(_replay(p.ctx, _refitted(p.selected, p.probes, gamma), None))


def _weigh(p: _Problem, keep: list, library: dict) -> tuple:
    """The out-of-fold block SSE of the term set ``keep`` (indices into the responses): fitted
    on each half with the selection's shifts and replayed, each half's hours predicted by the
    fit on the other (a set the model cannot run explains nothing: the library's instead)."""
    on = {}
    for half in ("scoring", "heldout"):
        fit = _coefficients(p.frame, p.resid, p.responses, p.probes, p.frame.rows(half),
                            p.w.noise, keep)
        on[half] = _channels(_replay(p.ctx, _refitted(p.selected, p.probes, fit.gamma),
                                     _source(fit, p.labels, p.X5, p.scale)))
        if on[half] is None:
            on[half] = library[half]
    return CF.out_of_fold_sse(p.frame, on["scoring"], on["heldout"])


def _contributions(p: _Problem, keep: list, point: float, before: tuple, library: dict,
                   ww) -> dict:
    """Each term's out-of-fold contribution to the set ``keep`` (whose cross-fitted shrinkage
    is ``point``): the shrinkage lost when the set is weighed without it (a lone term: its
    set's shrinkage). Terms are named in this order, largest first: the term that explains
    most of the gap where the fit did not look, whatever its standardised coefficient."""
    if len(keep) == 1:
        return {keep[0]: float(point)}
    out = {}
    for j in keep:
        after = _weigh(p, [k for k in keep if k != j], library)
        without, _ = cells.shrinkage_boot(before, after, ww.weights, ww.blocks)
        out[j] = float(point - without)
    return out


def _ordered(fit: _Fit, contribution: dict) -> _Fit:
    """``fit`` with its terms in decreasing ``contribution`` (terms without one last, in their
    order)."""
    order = sorted(range(len(fit.keep)),
                   key=lambda k: (-contribution.get(fit.keep[k], -np.inf), k))
    return _Fit([fit.keep[k] for k in order], fit.beta[order], fit.draws[:, order], fit.gamma,
                fit.note, fit.first)


def judge_terms(ctx: Context, selected: dict, terms: list, engine: Settings = Settings(),
                settings: DiscoverySettings = DiscoverySettings()) -> dict:
    """The cross-fitted judgement of one given term set (``terms``: (balance, driver) pairs) on
    top of ``selected``, as the stage weighs every set it proposes: fitted on each half,
    judged out of fold against the selection alone refitted on the same half. Its shrinkage of
    the out-of-fold J with a block-bootstrap CI at ``settings.level`` (one set, so no
    correction), and whether it passes the stage's bar (CI above zero, shrinkage at least
    ``min_shrinkage``). On a driver twin with the true terms this is the case's oracle: whether
    the stage could find the truth were it proposed."""
    out = {"terms": [f"{b}~{n}" for b, n in terms], "shrinkage": None, "ci_low": None,
           "ci_high": None, "passes": False, "note": ""}
    p = _problem(ctx, dict(selected or {}), engine, only=list(terms))
    if p is None:
        out["note"] = "the replay with the selected effects failed"
        return out
    if len(p.responses) != len(terms):
        out["note"] = "a term's driver cannot be computed or its replay failed"
        return out
    library = {half: _library(p, half) for half in ("scoring", "heldout")}
    if any(v is None for v in library.values()):
        out["note"] = "the replay with the selection refitted on a half failed"
        return out
    ww = CF.whole_window(p.frame, p.base, engine)
    before = CF.out_of_fold_sse(p.frame, library["scoring"], library["heldout"])
    after = _weigh(p, list(range(len(terms))), library)
    point, boot = cells.shrinkage_boot(before, after, ww.weights, ww.blocks)
    lo, hi = cells.quantile_ci(boot, settings.level)
    out.update({"shrinkage": float(point), "ci_low": float(lo), "ci_high": float(hi),
                "passes": bool(lo > 0 and point >= settings.min_shrinkage)})
    return out


# ------------------------------------------------------------------------ the stage
def discover(ctx: Context, selected: dict | None = None, engine: Settings = Settings(),
             settings: DiscoverySettings = DiscoverySettings()) -> dict:
    """The ``discovered`` record of one window on top of the ``selected`` effects (name ->
    magnitude, as the diagnosis fitted them): the terms, their coefficients with CIs, the
    flux each balance is estimated to miss and the shrinkage where the fit did not look, or
    why nothing was found. Units: coefficients in the balance's units per driver unit."""
    selected = dict(selected or {})
    record = {"ran": True, "method": METHODS[settings.judge],
              "settings": asdict(settings), "selected": selected, "selected_refit": selected,
              "found": False, "terms": [], "folds": [], "weighed": [],
              "fluxes": [], "heldout_J": None, "heldout_shrinkage": None, "ci_low": None,
              "ci_high": None, "note": ""}
    p = _problem(ctx, selected, engine)
    if p is None:
        record["note"] = "the replay with the selected effects failed"
        return record
    w, fr, base, X5, scale = p.w, p.frame, p.base, p.X5, p.scale
    responses, labels, probes, resid = p.responses, p.labels, p.probes, p.resid
    fit_on = ("scoring",) if settings.judge == "heldout" else ("scoring", "heldout")
    fits, sims, library = [], {}, {}
    for half in fit_on:
        fit = _fit_terms(fr, resid, responses, probes, fr.rows(half), w.noise, settings)
        if settings.judge == "crossfit":
            # what the terms are weighed against: the library alone, refitted on the same half
            library[half] = _library(p, half)
            if library[half] is None:
                record["note"] = f"the replay with the selection refitted on the {half} half failed"
                return record
        sim = library.get(half, base)
        if fit.keep and settings.judge == "heldout":
            sim = _channels(_replay(ctx, _refitted(selected, probes, fit.gamma),
                                    _source(fit, labels, X5, scale)))
            if sim is None:
                record["note"] = f"the replay with the sources fitted on the {half} half failed"
                return record
        fits.append(fit)
        sims[half] = sim
        record["folds"].append({"fit_on": half,
                                "terms": [f"{labels[j][1]}~{labels[j][2]}" for j in fit.keep],
                                "note": fit.note})
    if settings.judge == "heldout":
        final, contribution = fits[0], {}
        before = cells.block_sse(fr, base, fr.heldout)
        after = cells.block_sse(fr, sims["scoring"], fr.heldout)
        point, lo, hi = cells.shrinkage_ci(before, after, w.weights, w.heldout_blocks,
                                           settings.level)
        j_before = cells.objective(fr, base, "heldout")["J"]
        j_after = cells.objective(fr, sims["scoring"], "heldout")["J"]
    else:
        # each term set a half put forward is fitted on each half and judged on the other,
        # against the library alone refitted on that half; the best is named if its CI, at a
        # level corrected for the number of sets weighed, is above zero
        ww = CF.whole_window(fr, base, engine)
        before = CF.out_of_fold_sse(fr, library["scoring"], library["heldout"])
        weighed = []
        for keep, proposed in _candidates(fits, fit_on):
            after = _weigh(p, keep, library)
            point, boot = cells.shrinkage_boot(before, after, ww.weights, ww.blocks)
            weighed.append((float(point), keep, after, boot))
            record["weighed"].append({"terms": [f"{labels[j][1]}~{labels[j][2]}" for j in keep],
                                      "proposed": proposed, "shrinkage": float(point)})
        if not weighed:
            why = dict.fromkeys(f.note.removeprefix("nothing found: ") for f in fits)
            record["note"] = "nothing found on either half: " + "; ".join(why)
            record["heldout_J"] = {"before": float(cells.j_from_sse(before[0].sum(0),
                                                                     before[1].sum(0))),
                                   "after": None, "noise": w.j_noise}
            return record
        point, keep, after, boot = max(weighed, key=lambda x: x[0])
        lo, hi = cells.quantile_ci(boot, 1.0 - (1.0 - settings.level) / len(weighed))
        contribution = _contributions(p, keep, point, before, library, ww)
        final = _fit_terms(fr, resid, responses, probes, fr.rows("all"), w.noise, settings,
                           keep=keep)
        final = _ordered(final, contribution)
        j_before = float(cells.j_from_sse(before[0].sum(0), before[1].sum(0)))
        j_after = float(cells.j_from_sse(after[0].sum(0), after[1].sum(0)))
    record.update({"heldout_J": {"before": j_before, "after": j_after, "noise": w.j_noise},
                   "heldout_shrinkage": float(point), "ci_low": float(lo),
                   "ci_high": float(hi)})
    if not final.keep:
        record["note"] = final.note
        return record
    record["selected_refit"] = _refitted(selected, probes, final.gamma)
    q = (1 - settings.level) / 2
    kept_by = {j: [f["fit_on"] for f, fit in zip(record["folds"], fits) if j in fit.keep]
               for j in final.keep}
    for k, (j, b) in enumerate(zip(final.keep, final.beta)):
        bi, balance, name = labels[j]
        per_unit = UNIT_FLUX[balance] / scale[name]
        tlo, thi = np.quantile(final.draws[:, k], [q, 1 - q]) * per_unit
        record["terms"].append({
            "balance": balance, "driver": name, "driver_units": DRIVER_UNITS[name],
            "units": f"{dict(BALANCES)[balance]} per {DRIVER_UNITS[name]}",
            "coefficient": float(b * per_unit), "ci_low": float(tlo), "ci_high": float(thi),
            "kept_on": kept_by[j], "contribution": contribution.get(j),
            "description": DRIVER_DESCRIPTIONS[name]})
    source = _source(final, labels, X5, scale)
    for bi, (balance, units) in enumerate(BALANCES):
        if source[:, bi].any():
            record["fluxes"].append({"balance": balance, "units": units,
                                     "mean": float(source[:, bi].mean()),
                                     "min": float(source[:, bi].min()),
                                     "max": float(source[:, bi].max())})
    record["found"] = bool(lo > 0 and point >= settings.min_shrinkage)
    said = ", ".join(f"{t['balance']} ~ {t['driver']}" for t in record["terms"])
    where = JUDGED[settings.judge]
    record["note"] = (f"found: {said} ({where} shrinkage {point:.1%}, CI {lo:.1%} to {hi:.1%})"
                      if record["found"] else
                      f"nothing found: the fitted terms ({said}) do not shrink the gap where "
                      f"the fit did not look ({where} shrinkage {point:.1%}, CI {lo:.1%} to "
                      f"{hi:.1%}; needed: CI above zero and at least "
                      f"{settings.min_shrinkage:.0%})")
    return record


def should_run(diag) -> tuple[bool, str]:
    """Whether a diagnosis leaves something to discover: its held-out J after the selection
    exceeds ``residual_factor`` × the noise J and no input's closure fails (else: why not)."""
    st = diag.settings
    if diag.verdict.effect == "input_problem":
        return False, ("not run: an input's energy closure fails (verdict input_problem); mend "
                       "the input before looking for missing physics")
    after, j_noise = diag.heldout_J["after"], diag.noise["J_noise"]
    if after <= st["residual_factor"] * j_noise:
        return False, (f"not run: what the selection leaves (held-out J {after:.3f}) is within "
                       f"{st['residual_factor']} x the noise J {j_noise:.3f}")
    return True, ""


def with_discovery(ctx: Context, diag, settings: DiscoverySettings = DiscoverySettings()):
    """``diag`` with ``discovered`` filled: the stage's record where :func:`should_run` says
    so, else ``{"ran": False, "note": why}``."""
    run, why = should_run(diag)
    names = {f.name for f in fields(Settings)}
    engine = Settings(**{**{k: v for k, v in diag.settings.items() if k in names},
                         "effects": tuple(diag.settings["effects"])})
    diag.discovered = (discover(ctx, diag.selected_values, engine, settings) if run
                       else {"ran": False, "note": why})
    return diag


def driver_source(ctx: Context, terms: dict) -> np.ndarray:
    """The (N, 3) source of ``terms`` ((balance, driver) -> coefficient, in the balance's units
    per driver unit) on the context's 5-min grid, its drivers from the default replay: what a
    driver twin withholds."""
    res = R.replay(ctx)
    if not res.ok:
        raise RuntimeError(f"{ctx.id}: the default replay failed ({res.error})")
    X = drivers(ctx, res.states)
    out = np.zeros((len(X), integrate.NS))
    index = {b: k for k, (b, _) in enumerate(BALANCES)}
    for (balance, driver), coef in terms.items():
        if driver not in X:
            raise KeyError(f"{ctx.id}: driver {driver!r} cannot be computed for this window")
        out[:, index[balance]] += float(coef) * X[driver].to_numpy()
    return out
