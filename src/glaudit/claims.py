"""Every quantitative claim of the preprint, with our value and a computed verdict.

One :class:`Claim` per assertion of the preprint's text or tables. Each entry states the claim
in one sentence, the artifact and notebook it belongs to, and the rule that turns the numbers
into a verdict, fixed before the comparison. Its ``judge`` reads our committed outputs (the
CSV tables a profile wrote) and the preprint's value from :mod:`glaudit.preprint` — never a
literal here — and returns a :class:`Verdict`, one of :data:`VERDICTS`:

* ``holds`` — our interval supports the preprint's statement: it excludes zero on the side the
  preprint reports (a direction), holds the preprint's value (a number), lies within the margin
  (a tie), or the categorical outcome or exact count is the preprint's;
* ``contradicted`` — our interval excludes the preprint's sign, or the preprint's value where
  the scales are comparable (an effect as large as the preprint's is ruled out), or the
  categorical outcome or exact count differs;
* ``inconclusive`` — neither: the interval is too wide, or there is no replicate to give one
  (the reason says which, with the interval);
* ``untestable`` — the data a claim needs is not available here, with the reason.

Intervals are two-sided at :data:`LEVEL` (95 %): Student t over seeds (paired where the runs are
seed-matched, Welch otherwise) or over the unique calibration windows; for rank correlations
the exact permutation p and the bootstrap CI of :mod:`glaudit.stats`. Counts of calibration
contexts are counts of *windows*: the two missing-data policies give the same replay on every
window here, so a window counts once. Native returns are on gl-gym 0.3.2's reward scale, not
the preprint's (about 3,000 vs 170 per season), so their levels are never compared; signs,
PASS/FAIL, orderings and R² are.

A judge signals a table or row that its profile did not make by raising :class:`Missing`
(``untestable``); any other error inside a judge fails the evaluation.

:func:`evaluate` returns the whole table (``tables/claims.csv``, artifact ``ext:claims``);
:func:`results_markdown` renders the README's results table from it.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as sps

from glaudit import paths
from glaudit import preprint as PP
from glaudit.calibrate import near_bounds
from glaudit.data import csvio
from glaudit.gates import GUARD_C, window_changes, window_of
from glaudit.reproduce import atomic_write, read_manifest
from glaudit.tolerances import tolerance

HOLDS, CONTRADICTED, INCONCLUSIVE, UNTESTABLE = "holds", "contradicted", "inconclusive", \
    "untestable"
VERDICTS = (HOLDS, CONTRADICTED, INCONCLUSIVE, UNTESTABLE)
#: Two-sided level of every interval.
LEVEL = 0.95
#: Equivalence margin of a "near tie" in R² (Table S10: both rewards equally rule-like).
TIE_MARGIN_R2 = 0.02
#: Chance that one parameter placed uniformly in its range lies within 5 % of the range from
#: either bound (:func:`glaudit.calibrate.near_bounds`): the null of the near-bounds claim.
NEAR_BOUND_CHANCE = 0.10
#: Multiples of a column's reproduction tolerance (:mod:`glaudit.tolerances`) within which a
#: difference is not taken as evidence: a re-made table may move every cell by up to one
#: tolerance, so a verdict is read outside twice that band.
TOLERANCE_MARGIN = 2.0
#: A quantity is judged significant at this level (exact permutation p of a rank correlation;
#: binomial p of a near-bound count).
ALPHA = 0.05


@dataclass(frozen=True)
class Verdict:
    ours: str
    preprint: str
    verdict: str
    reason: str


class Missing(Exception):
    """What a claim reads is not in the tables (a profile that does not make it)."""


class Tables:
    """Read-only access to the CSV tables of one output folder (``tables/`` for ``paper``)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self._cache: dict[str, pd.DataFrame] = {}

    def get(self, name: str) -> pd.DataFrame | None:
        """The table ``name`` (``None`` when the folder has none); one that cannot be read
        whole (not a regular text file, truncated, no data rows) is a
        :class:`~glaudit.errors.DataError` naming it, never a silent "untestable"."""
        if name not in self._cache:
            p = self.folder / f"{name}.csv"
            self._cache[name] = csvio.read_csv_checked(p, numeric=[], max_bytes=MAX_TABLE_BYTES) \
                if p.exists() or p.is_symlink() else None
        return self._cache[name]

    def need(self, name: str, notebook: str) -> pd.DataFrame:
        """The table ``name``, or :class:`Missing` naming the notebook that makes it."""
        t = self.get(name)
        if t is None:
            raise Missing(f"table {name}.csv not made (run {notebook})")
        return t


MAX_TABLE_BYTES = 64 * 2**20


def row(t: pd.DataFrame, column: str, key, table: str) -> pd.Series:
    """The row of ``t`` whose ``column`` is ``key`` (compared as text), or :class:`Missing`."""
    hit = t[t[column].astype(str) == str(key)]
    if not len(hit):
        raise Missing(f"{table}.csv has no row {column} = {key!r} (not made by this profile)")
    return hit.iloc[0]


@dataclass(frozen=True)
class Claim:
    id: str
    artifact: str
    notebook: str
    claim: str
    rule: str
    tables: tuple[str, ...]
    judge: Callable[[Tables], Verdict]


REGISTRY: dict[str, Claim] = {}


def register(c: Claim) -> Claim:
    if c.id in REGISTRY:
        raise ValueError(f"claim id {c.id!r} registered twice")
    REGISTRY[c.id] = c
    return c


# ------------------------------------------------------------------ intervals
@dataclass(frozen=True)
class Interval:
    """An estimate with its two-sided :data:`LEVEL` interval and how it was made."""

    estimate: float
    low: float
    high: float
    how: str

    @property
    def finite(self) -> bool:
        return bool(np.isfinite([self.estimate, self.low, self.high]).all())

    def excludes_zero_on(self, sign: float) -> bool:
        return self.low > 0 if sign > 0 else self.high < 0

    def contains(self, v: float) -> bool:
        return self.low <= v <= self.high

    def text(self, digits: int = 3) -> str:
        if not self.finite:
            return f"{self.estimate:+.{digits}f} (no interval: {self.how})"
        return (f"{self.estimate:+.{digits}f} [{self.low:+.{digits}f}, "
                f"{self.high:+.{digits}f}]")


def t_interval(estimate: float, se: float, df: float, how: str) -> Interval:
    """Student-t interval ``estimate ± t(df) se``; no interval (NaN bounds) when ``df < 1``."""
    if not (np.isfinite(se) and np.isfinite(df) and df >= 1):
        return Interval(float(estimate), np.nan, np.nan, "fewer than two replicates")
    half = float(sps.t.ppf(0.5 + LEVEL / 2, df)) * float(se)
    return Interval(float(estimate), float(estimate) - half, float(estimate) + half,
                    f"{LEVEL:.0%} t interval, df {df:.3g} ({how})")


def mean_interval(values, how: str) -> Interval:
    """The t interval of the mean of ``values`` (NaN dropped)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if len(v) < 2:
        return Interval(float(v.mean()) if len(v) else np.nan, np.nan, np.nan,
                        "fewer than two replicates")
    return t_interval(float(v.mean()), float(v.std(ddof=1) / np.sqrt(len(v))), len(v) - 1,
                      f"{how}, n = {len(v)}")


def welch_interval(diff: float, sd_a: float, sd_b: float, n_a: int, n_b: int,
                   how: str) -> Interval:
    """Welch interval of a difference of two independent means (Welch–Satterthwaite df)."""
    va, vb = sd_a ** 2 / n_a, sd_b ** 2 / n_b
    se = float(np.sqrt(va + vb))
    df = (va + vb) ** 2 / (va ** 2 / (n_a - 1) + vb ** 2 / (n_b - 1)) \
        if n_a > 1 and n_b > 1 and va + vb > 0 else np.nan
    return t_interval(diff, se, df, f"{how}, Welch, n = {n_a} and {n_b}")


def widened(iv: Interval, tol: float) -> Interval:
    """``iv`` widened by a reproduction tolerance (:mod:`glaudit.tolerances`) on both sides:
    a systematic shift of every input within the tolerance cannot carry the verdict."""
    if not tol:
        return iv
    return Interval(iv.estimate, iv.low - tol, iv.high + tol,
                    f"{iv.how}, widened by the reproduction tolerance {tol:g}")


# ------------------------------------------------------------------ rules
def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{v:+.{digits}f}" if v < 0 or digits >= 3 else f"{v:.{digits}f}"
    return str(v)


def exact(ours, theirs, what: str, *, ours_text: str | None = None,
          theirs_text: str | None = None) -> Verdict:
    """A categorical outcome (PASS/FAIL, a name) or an exact count of the same protocol:
    ``holds`` when equal, else ``contradicted``."""
    ok = str(ours).strip().lower() == str(theirs).strip().lower()
    return Verdict(ours_text or _fmt(ours), theirs_text or _fmt(theirs),
                   HOLDS if ok else CONTRADICTED,
                   f"{what}: ours {ours}, preprint {theirs} (categorical or exact)")


def direction(iv: Interval, theirs: float, what: str, *, comparable: bool) -> Verdict:
    """A claim about the sign of ``theirs``. ``holds`` when ``iv`` excludes zero on its side;
    ``contradicted`` when ``iv`` excludes zero on the other side or, where the scales are
    ``comparable``, excludes the preprint's value itself; ``inconclusive`` otherwise."""
    ours, pre = iv.text(), _fmt(theirs)
    if not np.isfinite(iv.estimate):
        return Verdict("n/a", pre, UNTESTABLE, f"{what}: not computed")
    if not iv.finite:
        same = np.sign(iv.estimate) == np.sign(theirs)
        return Verdict(ours, pre, INCONCLUSIVE,
                       f"{what}: {'same' if same else 'opposite'} sign, but no interval "
                       f"({iv.how})")
    sign = np.sign(theirs)
    if iv.excludes_zero_on(sign):
        smaller = comparable and not iv.contains(theirs) and abs(iv.high if sign > 0
                                                                   else iv.low) < abs(theirs)
        return Verdict(ours, pre, HOLDS, f"{what}: the {iv.how} excludes zero on the "
                       f"preprint's side" + ("; the preprint's value lies above it"
                                             if smaller else ""))
    if iv.excludes_zero_on(-sign):
        return Verdict(ours, pre, CONTRADICTED, f"{what}: the {iv.how} excludes zero on the "
                       "side opposite to the preprint's")
    if comparable and not iv.contains(theirs):
        return Verdict(ours, pre, CONTRADICTED, f"{what}: the {iv.how} holds zero and excludes "
                       f"the preprint's {theirs:+.3f} (an effect that large is ruled out)")
    return Verdict(ours, pre, INCONCLUSIVE, f"{what}: the {iv.how} holds zero"
                   + (" and the preprint's value" if comparable else "")
                   + f" (width {iv.high - iv.low:.3g})")


def equivalence(iv: Interval, margin: float, what: str, preprint_text: str) -> Verdict:
    """A claimed tie: ``holds`` when ``iv`` lies within ±``margin``; ``contradicted`` when it
    lies wholly outside; ``inconclusive`` otherwise (too wide to decide)."""
    ours = iv.text()
    if not iv.finite:
        return Verdict(ours, preprint_text, INCONCLUSIVE, f"{what}: no interval ({iv.how})")
    if -margin <= iv.low and iv.high <= margin:
        return Verdict(ours, preprint_text, HOLDS,
                       f"{what}: the {iv.how} lies within ±{margin:g}")
    if iv.low > margin or iv.high < -margin:
        return Verdict(ours, preprint_text, CONTRADICTED,
                       f"{what}: the {iv.how} lies beyond ±{margin:g}")
    return Verdict(ours, preprint_text, INCONCLUSIVE,
                   f"{what}: the {iv.how} straddles ±{margin:g} (width {iv.high - iv.low:.3g})")


def within_range(ours: float, lo: float, hi: float, what: str) -> Verdict:
    """A deterministic statistic of the same data (no sampling replicate) against a range the
    preprint states: ``holds`` inside it, ``contradicted`` outside."""
    ok = lo <= ours <= hi
    return Verdict(f"{ours:.3f}", f"{lo:g}-{hi:g}", HOLDS if ok else CONTRADICTED,
                   f"{what}: {'inside' if ok else 'outside'} the preprint's range")


def no_replicate(ours: float, theirs: float, what: str) -> Verdict:
    """One number, no replicate to estimate its noise: never ``holds``; the sign is reported."""
    if not np.isfinite(ours):
        return Verdict("n/a", _fmt(theirs), UNTESTABLE, f"{what}: not computed")
    same = np.sign(ours) == np.sign(theirs)
    return Verdict(f"{ours:+.3f}", _fmt(theirs), INCONCLUSIVE,
                   f"{what}: {'same' if same else 'opposite'} sign, but one replicate gives no "
                   "noise estimate")


def correlation(rho: float, p_perm: float, lo: float, hi: float, theirs: float, n: int,
                what: str) -> Verdict:
    """A rank correlation the preprint reports as ``theirs``: ``holds`` when ours has its sign
    with exact permutation p < :data:`ALPHA`; ``contradicted`` when our bootstrap CI excludes
    the preprint's rho (or excludes zero on the other side); ``inconclusive`` otherwise."""
    ours = f"rho {rho:+.3f} [{lo:+.3f}, {hi:+.3f}], p {p_perm:.3f} (n={n})"
    pre = f"rho {theirs:+.3f}"
    if np.sign(rho) == np.sign(theirs) and p_perm < ALPHA:
        return Verdict(ours, pre, HOLDS, f"{what}: the preprint's sign, permutation p < {ALPHA}")
    if not lo <= theirs <= hi:
        return Verdict(ours, pre, CONTRADICTED,
                       f"{what}: our 95 % bootstrap CI excludes the preprint's rho")
    return Verdict(ours, pre, INCONCLUSIVE,
                   f"{what}: permutation p {p_perm:.3f} >= {ALPHA}; our CI holds the "
                   "preprint's rho" + (" and zero" if lo <= 0 <= hi else ""))


def _windows(t: pd.DataFrame, value_columns: list[str]) -> pd.DataFrame:
    """Per-context rows collapsed to one per calibration window (the context id without its
    missing-data policy), the mean over policies; the ``Mean`` summary row dropped."""
    t = t[t["context"].astype(str) != "Mean"].copy()
    t["window"] = t["context"].map(window_of)
    for c in value_columns:
        t[c] = t[c].astype(float)
    return t.groupby("window", sort=True)[value_columns].mean()


# ------------------------------------------------------------------ 00 data
def _rows(quantity_prefix: str, key: str, divide: int = 1):
    def judge(T):
        t = T.need("data_contract_rows_vs_preprint", "00_data")
        hit = t[t["quantity"].astype(str).str.startswith(quantity_prefix)]
        if not len(hit):
            raise Missing(f"data_contract_rows_vs_preprint.csv has no row {quantity_prefix!r}")
        ours, theirs = float(hit.iloc[0]["here"]), PP.CONTRACT_ROWS[key] / divide
        return exact(round(ours), round(theirs), f"{quantity_prefix} (exact count)")
    return judge


register(Claim("data.weather_rows", "data:contract_rows_vs_preprint", "00_data",
               "The AGC2 weather table has the preprint's number of 5-min rows.",
               "exact count: holds when equal", ("data_contract_rows_vs_preprint",),
               _rows("AGC2 5-min weather rows", "weather_rows")))
register(Claim("data.hourly_rows_per_team", "data:contract_rows_vs_preprint", "00_data",
               "The replay contract gives one sixth of the preprint's six-team hourly "
               "action/target rows per AGC2 team (only Reference's climate file is present here).",
               "exact count: holds when the per-team count equals the preprint's total / 6",
               ("data_contract_rows_vs_preprint",),
               _rows("AGC2 hourly rows per team", "hourly_rows_six_teams", 6)))


# ------------------------------------------------------------------ 02 learnability
_500K = "tab_500k"
for _name, _key in (("scalar_tomato", "Scalar-reward tomato baseline"),
                    ("component_tomato", "Component-reward tomato"),
                    ("component_cucumber", "Component-reward cucumber")):
    def _pass(T, _key=_key):
        r = row(T.need(_500K, "02_learnability"), "config", _key, _500K)
        return exact(r["status"], PP.TAB_500K[_key][4], "rule-floor gate over the seeds at 500k")
    register(Claim(f"learnability.{_name}.floor", "tab:500k", "02_learnability",
                   f"{_key}: every seed clears the rule-controller floor at 500k steps (PASS).",
                   "categorical: holds when our PASS/FAIL equals the preprint's", (_500K,), _pass))

for _name, _key in (("component_tomato", "Component-reward tomato"),
                    ("component_cucumber", "Component-reward cucumber")):
    def _margin(T, _key=_key):
        r = row(T.need(_500K, "02_learnability"), "config", _key, _500K)
        n = int(float(r["n_seeds"]))
        iv = t_interval(float(r["margin_vs_scalar"]), float(r["margin_sd"]) / np.sqrt(n), n - 1,
                        "seed-paired")
        return direction(iv, PP.TAB_500K[_key][2], "native-return margin over scalar",
                         comparable=False)
    register(Claim(f"learnability.{_name}.margin", "tab:500k", "02_learnability",
                   f"{_key} earns a higher native return than the scalar baseline "
                   f"(preprint margin +{PP.TAB_500K[_key][2]}).",
                   "direction: holds when the 95 % t interval of the seed-paired margin excludes "
                   "zero on the positive side (levels are not compared: reward scales differ)",
                   (_500K,), _margin))


# ------------------------------------------------------------------ 03 CO2 timing
for _seed in PP.CO2_TIMING:
    for _col, _what in (("contrast_margin", "day-night CO2 contrast margin"),
                        ("margin_100-200", "CO2 margin at 100-200 W m-2 radiation")):
        def _contrast(T, _seed=_seed, _col=_col, _what=_what):
            r = row(T.need("S12_co2_timing", "03_co2_timing"), "replay_seed", _seed,
                    "S12_co2_timing")
            return no_replicate(float(r[_col]), PP.CO2_TIMING[_seed][_col],
                                f"{_what}, replay seed {_seed}")
        _suffix = "contrast" if _col == "contrast_margin" else "bin_100_200"
        _text = ("separates day from night CO2 actions more than the scalar reward"
                 if _col == "contrast_margin" else
                 "doses CO2 more than the scalar reward at 100-200 W m-2 radiation")
        register(Claim(f"co2_timing.seed{_seed}.{_suffix}", "S12", "03_co2_timing",
                       f"The component reward {_text} in the replay of training seed {_seed} "
                       f"(preprint {PP.CO2_TIMING[_seed][_col]:+.3f}).",
                       "one replay, no noise estimate: inconclusive at best; the sign is "
                       "reported", ("S12_co2_timing",), _contrast))


# ------------------------------------------------------------------ 04 ablation
_S1_ROWS = {"co2": "No gated CO2 term", "actuation_proxy": "No actuation proxy",
            "humidity": "No humidity term", "screen": "No screen term"}
for _name, _row in _S1_ROWS.items():
    def _ablation(T, _row=_row):
        t = T.need("S1_ablation", "04_ablation")
        full = row(t, "configuration", "Full component-reward tomato", "S1_ablation")
        r = row(t, "configuration", _row, "S1_ablation")
        iv = welch_interval(float(r["delta_vs_full"]), float(r["native_sd"]),
                            float(full["native_sd"]), 3, 3, "ablation minus full")
        return direction(iv, PP.S1[_row][2], "native return change against the full reward",
                         comparable=False)
    register(Claim(f"ablation.{_name}.sign", "S1", "04_ablation",
                   f"{_row}: removing the term changes the native return in the preprint's "
                   f"direction ({PP.S1[_row][2]:+.3f}).",
                   "direction: holds when the 95 % Welch interval of our change excludes zero "
                   "on the preprint's side (3 seeds each)", ("S1_ablation",), _ablation))

for _comp, _val in PP.S2.items():
    def _index(T, _comp=_comp, _val=_val):
        r = row(T.need("S2_one_out_ranking", "04_ablation"), "component", _comp,
                "S2_one_out_ranking")
        iv = t_interval(float(r["one_out_index"]), float(r["se"]), 2, "over 3 seeds")
        return direction(iv, _val, "one-out index (our definition; see 04)", comparable=False)
    register(Claim(f"ablation.one_out.{_comp.lower().replace(' ', '_').replace('/', '_')}",
                   "S2", "04_ablation",
                   f"One-out index of {_comp} has the preprint's sign ({_val:+.4f}).",
                   "direction: holds when the 95 % t interval (3 seeds) excludes zero on the "
                   "preprint's side; the index definitions differ (ours about 1.8x the "
                   "preprint's on its own S1), so values are not compared",
                   ("S2_one_out_ranking",), _index))

for _pair, _val in PP.S3.items():
    def _s3(T, _pair=_pair, _val=_val):
        t = T.need("ext_S3_all_pairs", "04_ablation")
        if _pair not in set(t["pair"]):
            return Verdict("n/a", f"{_val:+.4f}", UNTESTABLE, f"pair {_pair} not trained")
        r = row(t, "pair", _pair, "ext_S3_all_pairs")
        iv = t_interval(float(r["interaction_index"]), float(r["se"]), 2, "over 3 seeds")
        return direction(iv, _val, "pairwise interaction index (our definition; see 04)",
                         comparable=False)
    register(Claim(f"ablation.pair.{_pair.lower().replace(' x ', '+').replace(' ', '_').replace('/', '_')}",
                   "S3", "04_ablation",
                   f"{_pair} is a positive interaction, among the preprint's top five "
                   f"({_val:+.4f}).",
                   "direction: holds when the 95 % t interval (3 seeds) excludes zero on the "
                   "positive side", ("ext_S3_all_pairs",), _s3))


# ------------------------------------------------------------------ 05 comparability
def _w1_per_window(t: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """``ext_comparability_rows`` per calibration window and ``keys``: ``a`` the default's W1,
    ``b`` the candidate's, each the mean over the window's policies."""
    t = t.assign(window=t["context"].map(window_of), a=t["w1_default"].astype(float),
                 b=t["w1_candidate"].astype(float))
    return t.groupby(["window", *keys])[["a", "b"]].mean()


def _w1(scale: str, pre_key: str):
    def judge(T):
        t = T.need("ext_comparability_rows", "05_comparability")
        t = t[t["scale"].astype(str) == scale].copy()
        if not len(t):
            raise Missing(f"ext_comparability_rows.csv has no {scale} rows")
        w = _w1_per_window(t, ["component"])
        w["d"] = w["a"] - w["b"]
        pa, pb = PP.WASSERSTEIN[pre_key]
        iv = widened(mean_interval(w["d"], "over window x component rows"),
                     TOLERANCE_MARGIN * tolerance("ext_comparability_rows.csv", "w1_candidate"))
        v = direction(iv, pa - pb, f"mean {scale} W1, default minus candidate",
                      comparable=False)
        return Verdict(f"{w['a'].mean():.4f} -> {w['b'].mean():.4f}; difference {v.ours}",
                       f"{pa:.4f} -> {pb:.4f}", v.verdict, v.reason)
    return judge


for _scale, _key in (("timestep", "timestep"), ("daily_sum", "daily_sum")):
    register(Claim(f"comparability.w1_{_scale}", "S7", "05_comparability",
                   f"The calibrated candidate moves the components' {_scale} distributions "
                   "closer to the logs (E1: mean Wasserstein-1 decreases).",
                   "direction: holds when the 95 % t interval of the mean W1 decrease over "
                   "(window, component) rows excludes zero on the positive side",
                   ("ext_comparability_rows",), _w1(_scale, _key)))


def _largest_original_w1(T):
    t = T.need("S6_original_w1", "05_comparability")
    top = t.sort_values("original_w1", ascending=False).iloc[0]
    pre = max(PP.S6_ORIGINAL_W1, key=PP.S6_ORIGINAL_W1.get)
    return exact(top["component"], pre, "largest original (unmatched-scale) W1",
                 ours_text=f"{top['component']} {float(top['original_w1']):.3f}",
                 theirs_text=f"{pre} {PP.S6_ORIGINAL_W1[pre]:.3f}")


register(Claim("comparability.original_w1_top", "S6", "05_comparability",
               "Before scale matching, temperature comfort dominates the component gap "
               "(aggregation-scale contamination: 96 summed timestep scores vs a daily proxy).",
               "categorical: holds when our largest original W1 is the preprint's component",
               ("S6_original_w1",), _largest_original_w1))


def _temperature_comfort_w1(T) -> pd.Series:
    return row(T.need("S6_original_w1", "05_comparability"), "component",
               "Temperature comfort", "S6_original_w1")


def _s6_matched(T):
    r = _temperature_comfort_w1(T)
    a, b = float(r["original_w1"]), float(r["matched_w1"])
    return exact(b < a / 2, True, "temperature-comfort W1 falls by more than half when the "
                 "simulator's daily mean replaces its 96-step sum",
                 ours_text=f"{a:.3f} -> {b:.3f}", theirs_text="about 5 -> 0.07-0.10")


register(Claim("comparability.matched_scale", "S6", "05_comparability",
               "Matching the aggregation scale (daily mean instead of the 96-step sum) removes "
               "most of the temperature-comfort gap.",
               "a deterministic statistic of the logged days: holds when the matched-scale W1 "
               "is below half the original W1", ("S6_original_w1",), _s6_matched))


def _s6_matched_range(T):
    return within_range(float(_temperature_comfort_w1(T)["matched_w1"]), *PP.S6_MATCHED_RANGE,
                        "matched-scale temperature-comfort W1")


register(Claim("comparability.matched_scale_range", "S6", "05_comparability",
               "After scale matching the temperature-comfort gap is "
               f"{PP.S6_MATCHED_RANGE[0]:g}-{PP.S6_MATCHED_RANGE[1]:g} reward units.",
               "a deterministic statistic of the logged days: holds inside the preprint's "
               "range", ("S6_original_w1",), _s6_matched_range))


# ------------------------------------------------------------------ 06 calibration
_GATES = "tab_calibration_first_gates"
_GATE_COLUMNS = ["delta_J", "delta_T_rmse", "delta_RH_rmse", "delta_CO2_rmse",
                 "default_T_rmse", "candidate_T_rmse"]


def _calibration_windows(T) -> pd.DataFrame:
    return _windows(T.need(_GATES, "06_calibration"), _GATE_COLUMNS)


for _col, _key, _what in (("delta_J", "delta_J", "validation J"),
                          ("delta_T_rmse", "delta_T_rmse", "validation temperature RMSE"),
                          ("delta_RH_rmse", "delta_RH_rmse", "validation RH RMSE"),
                          ("delta_CO2_rmse", "delta_CO2_rmse", "validation CO2 RMSE")):
    def _cal(T, _col=_col, _key=_key, _what=_what):
        w = _calibration_windows(T)[_col].dropna()
        # the estimate is the table's mean row (reproducible to its tighter tolerance; each
        # window under both identical policies), the spread over the unique windows its se
        mean = float(row(T.need(_GATES, "06_calibration"), "context", "Mean", _GATES)[_col])
        iv = t_interval(mean, float(w.std(ddof=1) / np.sqrt(len(w))), len(w) - 1,
                        f"over calibration windows, n = {len(w)}") if len(w) > 1 else \
            Interval(mean, np.nan, np.nan, "fewer than two windows")
        return direction(iv, PP.CALIBRATION_GATES_MEAN[_key],
                         f"mean improvement of {_what} over default (positive = better)",
                         comparable=False)
    register(Claim(f"calibration.{_col}", "tab:calibration_first_gates", "06_calibration",
                   f"The selected calibration candidate improves the mean {_what} over the "
                   f"default parameters (preprint {PP.CALIBRATION_GATES_MEAN[_key]:+.3f}).",
                   "direction: holds when the 95 % t interval of the mean improvement over the "
                   "unique windows excludes zero on the positive side (the windows differ from "
                   "the preprint's, so values are not compared)", (_GATES,), _cal))


def _gate_counts(T) -> tuple[int, int, int]:
    """Windows whose validation J improves, windows whose temperature RMSE worsens by more than
    the guard under either policy, and windows (:func:`glaudit.gates.window_changes`, as the
    gate counts them)."""
    t = T.need(_GATES, "06_calibration")
    t = t[t["context"].astype(str) != "Mean"]
    w = window_changes(pd.DataFrame({
        "context": t["context"].astype(str), "delta_J": t["delta_J"].astype(float),
        "worse_T": t["candidate_T_rmse"].astype(float) - t["default_T_rmse"].astype(float)}))
    return int((w["delta_J"] > 0).sum()), int((w["worse_T"] > GUARD_C).sum()), len(w)


def _gate(T):
    improved, worse, n = _gate_counts(T)
    ok = improved * 2 > n and worse == 0
    return exact("passed" if ok else "failed", "passed",
                 "the preprint's gate: validation J improves on most windows and none worsens "
                 "its temperature RMSE by more than 1 °C",
                 ours_text=f"gate {'passed' if ok else 'failed'}: J improves on {improved}/{n} "
                           f"windows, {worse}/{n} worsen T by > 1 °C",
                 theirs_text=f"gate passed: {PP.S7_ROLLOUT_IMPROVED[0]}/"
                             f"{PP.S7_ROLLOUT_IMPROVED[1]} rows improve, "
                             f"{PP.S7_GUARD_DEGRADED[0]}/{PP.S7_GUARD_DEGRADED[1]} degrade")


def _guard(T):
    _, worse, n = _gate_counts(T)
    return exact(worse, PP.S7_GUARD_DEGRADED[0], "windows whose validation temperature RMSE "
                 "worsens by more than 1 °C", ours_text=f"{worse}/{n} windows",
                 theirs_text=f"{PP.S7_GUARD_DEGRADED[0]}/{PP.S7_GUARD_DEGRADED[1]} rows")


def _row_support(T):
    t = _w1_per_window(T.need("ext_comparability_rows", "05_comparability"),
                       ["component", "scale"])
    informative = t[~((t["a"] == 0) & (t["b"] == 0))]
    tol = TOLERANCE_MARGIN * tolerance("ext_comparability_rows.csv", "w1_candidate")
    imp = int((informative["b"] < informative["a"] - tol).sum())
    worse = int((informative["b"] > informative["a"] + tol).sum())
    n = len(informative)
    ours = (f"{imp}/{n} (window, component, scale) rows improve, {worse} worsen, "
            f"{n - imp - worse} within the reproduction tolerance")
    pre = (f"{PP.WASSERSTEIN['rows_improved'][0]}/{PP.WASSERSTEIN['rows_improved'][1]} rows "
           "(its own rows)")
    if imp * 2 > n:
        return Verdict(ours, pre, HOLDS, "more than half of the informative rows improve")
    if worse * 2 >= n:
        return Verdict(ours, pre, CONTRADICTED, "at least half of the informative rows worsen "
                       "beyond the reproduction tolerance")
    return Verdict(ours, pre, INCONCLUSIVE, "neither half improves nor half worsens beyond the "
                   f"reproduction tolerance ({tol:g})")


def _four_contexts(T):
    w = _calibration_windows(T)
    w = w[w.index.str.startswith("agc2/")]
    if not len(w):
        raise Missing(f"{_GATES}.csv has no AGC2 window")
    ok = (w[["delta_J", "delta_RH_rmse", "delta_CO2_rmse"]] > 0).all(axis=1)
    return exact(bool(ok.all()), True, "J, RH and CO2 RMSE improve in every AGC2 window",
                 ours_text=f"{int(ok.sum())}/{len(w)} windows",
                 theirs_text=f"{len(PP.CALIBRATION_CONTEXTS)}/{len(PP.CALIBRATION_CONTEXTS)} "
                             "contexts")


register(Claim("calibration.guard", "S7", "05_comparability",
               "No context's validation temperature RMSE worsens by more than 1 °C under the "
               "selected candidate.",
               "exact count over unique windows: holds when none degrades by more than 1 °C",
               (_GATES,), _guard))
register(Claim("comparability.row_support", "S7", "05_comparability",
               "Most component rows move closer to the logs under the candidate (E1 row support).",
               "exact count over unique (window, component, scale) rows that are not zero vs "
               "zero: holds when more than half improve (the preprint's 62/112 counts its own "
               "rows: the ratios are not compared)", ("ext_comparability_rows",), _row_support))
register(Claim("calibration.gate", "S7", "05_comparability",
               "The selected candidate passes the calibration-first gate.",
               "categorical over unique windows: holds when J improves on most windows and the "
               "temperature guard holds", (_GATES,), _gate))
register(Claim("calibration.all_four_contexts", "figS3", "06_calibration",
               "Objective, RH and CO2 RMSE improve in every unique AGC2 calibration context "
               f"(the preprint's four: {', '.join(PP.CALIBRATION_CONTEXTS)}).",
               "exact count over unique AGC2 windows: holds when all improve",
               (_GATES,), _four_contexts))


def _s14(T):
    t = T.need("S14_near_bounds", "06_calibration")
    at = t[t["at_or_near_bound"].astype(str).isin(["lower", "upper"])]
    pre = near_bounds(PP.CALIBRATION_SELECTED)  # the same rule applied to the preprint's vector
    pre = pre[pre["at_or_near_bound"].isin(["lower", "upper"])]
    fmt = lambda d: ", ".join(f"{r.parameter} ({r.at_or_near_bound})" for r in d.itertuples())
    shared = sorted(set(at["parameter"]) & set(pre["parameter"]))
    k, n = len(at), len(t)
    p = float(sps.binomtest(k, n, NEAR_BOUND_CHANCE, alternative="greater").pvalue)
    why = (f"{k} of {n} selected parameters within 5 % of the range from a bound; a uniform "
           f"placement gives each a {NEAR_BOUND_CHANCE:.0%} chance (binomial p {p:.3f}); shared "
           f"with the preprint's: {', '.join(shared) or 'none'}")
    return Verdict(fmt(at) or "none", fmt(pre) or "none", HOLDS if p < ALPHA else INCONCLUSIVE,
                   why)


register(Claim("calibration.near_bounds", "S14", "06_calibration",
               "The selected calibration candidate puts several parameters at or near the "
               "effective search bounds (so they are not identifiable equipment estimates).",
               "holds when more parameters lie within 5 % of a bound than uniform placement "
               f"gives by chance (one-sided binomial p < {ALPHA}); inconclusive otherwise",
               ("S14_near_bounds",), _s14))


# ------------------------------------------------------------------ 07 actuation sweep
def _sweep(T):
    t = T.need("S4_actuation_sweep", "07_actuation_sweep")
    s = row(t, "configuration", "Scalar baseline", "S4_actuation_sweep")
    comp = t[(t["configuration"] == "Component reward")
             & (t["proxy_weight"].astype(str) == "0.5")]
    if not len(comp):
        raise Missing("S4_actuation_sweep.csv has no component row at weight 0.5")
    c = comp.iloc[0]
    ref_c, ref_s = PP.S4[("Component reward", 0.5)][0], PP.S4[("Scalar baseline", "fixed")][0]
    iv = welch_interval(float(c["reward_mean"]) - float(s["reward_mean"]),
                        float(c["reward_sd"]), float(s["reward_sd"]), 3, 3,
                        "component at 0.5 minus scalar")
    return direction(iv, ref_c - ref_s, "reward mean, component at proxy weight 0.5 minus "
                     "scalar", comparable=False)


register(Claim("actuation.weight_0.5", "S4", "07_actuation_sweep",
               "At actuation-proxy weight 0.5 the component reward beats the scalar baseline "
               f"({PP.S4[('Component reward', 0.5)][0]:.4f} vs "
               f"{PP.S4[('Scalar baseline', 'fixed')][0]:.4f}).",
               "direction: holds when the 95 % Welch interval (3 seeds each) excludes zero on "
               "the positive side", ("S4_actuation_sweep",), _sweep))


# ------------------------------------------------------------------ 08 log scoring
def _bridge_row(T, label: str) -> pd.Series:
    return row(T.need("S13_real_log_bridge", "08_agc_scoring"), "row", label,
               "S13_real_log_bridge")


def _s13(label: str, theirs: float):
    def judge(T):
        r = _bridge_row(T, label)
        if not np.isfinite(float(r["rho"])):
            return Verdict("n/a", f"rho {theirs:+.3f}", UNTESTABLE, str(r["status"]))
        return correlation(float(r["rho"]), float(r["p_permutation"]), float(r["ci_low"]),
                           float(r["ci_high"]), theirs, int(float(r["n"])),
                           "team-level Spearman rho")
    return judge


def _s13_ci(label: str, pre_ci: tuple[float, float]):
    def judge(T):
        r = _bridge_row(T, label)
        pre = f"[{pre_ci[0]:+.3f}, {pre_ci[1]:+.3f}]"
        if not np.isfinite(float(r["rho"])):
            return Verdict("n/a", pre, UNTESTABLE, str(r["status"]))
        lo, hi = float(r["ci_low"]), float(r["ci_high"])
        ok = lo <= 0 <= hi
        return Verdict(f"[{lo:+.3f}, {hi:+.3f}]", pre, HOLDS if ok else CONTRADICTED,
                       "our 95 % bootstrap CI " + ("also reaches zero" if ok else
                                                    "excludes zero") +
                       ": the sign is " + ("not" if ok else "") + " established at 95 %")
    return judge


_BRIDGE_LABEL = {ds: ds.upper() if ds != "pooled" else "pooled z-scored" for ds, _ in PP.BRIDGE}
for (_ds, _score), _v in PP.BRIDGE.items():
    _label = f"{_BRIDGE_LABEL[_ds]} {_score}"
    register(Claim(f"bridge.{_ds}.{_score}", "S13", "08_agc_scoring",
                   f"{_label}: team scores rank with team yields (Spearman rho {_v[0]:+.3f}).",
                   f"correlation: holds when our rho has the preprint's sign with exact "
                   f"permutation p < {ALPHA}; contradicted when our 95 % bootstrap CI excludes "
                   "the preprint's rho; inconclusive otherwise", ("S13_real_log_bridge",),
                   _s13(_label, _v[0])))
for (_ds, _score), _ci in PP.BRIDGE_CI.items():
    _label = f"{_BRIDGE_LABEL[_ds]} {_score}"
    register(Claim(f"bridge.{_ds}.{_score}.ci", "S13", "08_agc_scoring",
                   f"{_label}: the 95 % bootstrap CI of rho reaches zero ({_ci[0]:+.3f} to "
                   f"{_ci[1]:+.3f}), so the sign is not established.",
                   "holds when our 95 % bootstrap CI also holds zero; contradicted when it "
                   "excludes zero", ("S13_real_log_bridge",), _s13_ci(_label, _ci)))


def _delta_rho(T):
    return Verdict("n/a", f"{PP.BRIDGE_DELTA_RHO_AGC1:+.3f}", UNTESTABLE,
                   "the preprint does not define the 'earlier physics-prior variant' it "
                   "compares with, so there is nothing to recompute")


register(Claim("bridge.agc1.delta_rho", "S13", "08_agc_scoring",
               "On AGC1 the conditional composite prior improves over an earlier physics-prior "
               f"variant by delta rho {PP.BRIDGE_DELTA_RHO_AGC1:+.3f}.",
               "untestable: the comparison variant is not specified", (), _delta_rho))


def _fdr(T):
    t = T.need("ext_agc_correlations", "08_agc_scoring")
    tested = t[t["status"] == "tested"]
    q = float(tested["q_bh"].astype(float).min()) if len(tested) else float("nan")
    if not np.isfinite(q):
        raise Missing("ext_agc_correlations.csv has no tested row")
    return exact(q > 0.05, True, "no correlation survives BH-FDR at 0.05",
                 ours_text=f"min q {q:.3f} over {len(tested)} tests",
                 theirs_text=f"q {PP.BRIDGE_Q_STRONGEST:.3f}")


register(Claim("bridge.fdr", "S13", "08_agc_scoring",
               "After BH-FDR control over the family of team-level tests, even the strongest "
               "log-scoring signals stay above q = 0.05 (directional calibration signals only).",
               "exact: holds when the smallest BH-FDR q over every tested row exceeds 0.05",
               ("ext_agc_correlations",), _fdr))


# ------------------------------------------------------------------ 09 rule fidelity
_RF = "tab_rule_fidelity"
for _act, _ref in PP.RULE_FIDELITY.items():
    def _rule_fidelity_judge(T, _act=_act, _ref=_ref):
        r = row(T.need(_RF, "09_rule_fidelity"), "actuator", _act, _RF)
        n = int(float(r["n_seeds"]))
        iv = t_interval(float(r["delta_r2"]), float(r["delta_r2_se"]), n - 1, "seed-paired")
        return direction(iv, _ref[0] - _ref[1], "depth-4 tree R², component minus scalar",
                         comparable=True)
    register(Claim(f"rule_fidelity.{_act}", "tab:rule_fidelity", "09_rule_fidelity",
                   f"{_act} is more rule-approximable (depth-4 tree R²) under the component "
                   f"reward ({_ref[0]:.3f} vs {_ref[1]:.3f}).",
                   "direction on a comparable scale: holds when the 95 % t interval of the "
                   "seed-paired R² difference excludes zero on the positive side; contradicted "
                   "when it excludes zero on the negative side or excludes the preprint's "
                   "difference", (_RF,), _rule_fidelity_judge))

    def _top_feature(T, _act=_act, _ref=_ref):
        r = row(T.need(_RF, "09_rule_fidelity"), "actuator", _act, _RF)
        ours = f"{r['top_component']} / {r['top_scalar']}"
        theirs = f"{_ref[2]} / {_ref[3]}"
        return exact(ours, theirs, "most important feature under the component / scalar "
                     "reward (the mode over seeds)")
    register(Claim(f"rule_fidelity.{_act}.top_feature", "tab:rule_fidelity", "09_rule_fidelity",
                   f"The depth-4 tree of {_act} splits first on {_ref[2]} under the component "
                   f"reward and on {_ref[3]} under the scalar reward.",
                   "categorical: holds when both most important features are the preprint's",
                   (_RF,), _top_feature))

_CAL_RUNS = "ext_calibrated_rule_fidelity_runs"


def _per_seed(T, name: str, kind: str) -> pd.DataFrame:
    """Mean R² over actuators per seed (rows) and configuration (columns)."""
    t = T.need(name, "09_rule_fidelity")
    if "kind" in t.columns:
        t = t[t["kind"].astype(str) == kind]
    t = t.assign(r2=t["r2"].astype(float))
    m = t.groupby(["seed", "config"])["r2"].mean().unstack("config")
    if not {"component", "scalar"} <= set(m.columns):
        raise Missing(f"{name}.csv lacks a configuration")
    return m.dropna()


def _s10(kind: str, key: str):
    def judge(T):
        m = _per_seed(T, _CAL_RUNS, kind)
        iv = mean_interval(m["component"] - m["scalar"], "seed-paired")
        pre = PP.S10[key]
        return equivalence(iv, TIE_MARGIN_R2, f"calibrated {kind} R², component minus scalar",
                           f"{pre[0]:.3f} vs {pre[1]:.3f} (difference {pre[1] - pre[0]:+.3f})")
    return judge


register(Claim("rule_fidelity.calibrated_tie", "S10", "09_rule_fidelity",
               "In the calibrated simulator both rewards are near-equally rule-approximable "
               f"(mean tree R² {PP.S10['tree_r2'][0]:.3f} scalar vs {PP.S10['tree_r2'][1]:.3f}).",
               f"equivalence: holds when the 95 % t interval of the seed-paired difference "
               f"lies within ±{TIE_MARGIN_R2:g}; contradicted when it lies beyond",
               (_CAL_RUNS,), _s10("tree", "tree_r2")))
register(Claim("rule_fidelity.calibrated_forest_tie", "S10", "09_rule_fidelity",
               "In the calibrated simulator random forests approximate both rewards' actuators "
               f"near-equally (R² {PP.S10['forest_r2'][0]:.3f} scalar vs "
               f"{PP.S10['forest_r2'][1]:.3f}).",
               f"equivalence: holds when the 95 % t interval of the seed-paired difference "
               f"lies within ±{TIE_MARGIN_R2:g}; contradicted when it lies beyond",
               (_CAL_RUNS,), _s10("forest", "forest_r2")))


def _convergence(T):
    default = _per_seed(T, "ext_rule_fidelity_runs", "tree")
    calibrated = _per_seed(T, _CAL_RUNS, "tree")
    seeds = default.index.intersection(calibrated.index)
    shrink = ((default["component"] - default["scalar"])
              - (calibrated["component"] - calibrated["scalar"])).loc[seeds]
    pre_default = float(np.mean([v[0] - v[1] for v in PP.RULE_FIDELITY.values()]))
    pre_cal = PP.S10["tree_r2"][1] - PP.S10["tree_r2"][0]
    return direction(mean_interval(shrink, "seed-matched"), pre_default - pre_cal,
                     "fall of the component-minus-scalar tree R² from the default to the "
                     "calibrated simulator", comparable=True)


register(Claim("rule_fidelity.convergence", "S10", "09_rule_fidelity",
               "Rule fidelity converges after facility adaptation: the component reward's "
               "advantage in mean tree R² in the default simulator (tab:rule_fidelity) shrinks "
               "to a tie in the calibrated one.",
               "direction on a comparable scale: holds when the 95 % t interval of the fall of "
               "the seed-matched R² advantage excludes zero on the positive side; contradicted "
               "when it excludes zero below or excludes the preprint's fall",
               ("ext_rule_fidelity_runs", _CAL_RUNS), _convergence))


def _s11(T):
    t = T.need("S11_depth_sensitivity", "09_rule_fidelity")
    ok, ours = True, []
    for cfg, g in t.groupby("configuration"):
        r2 = g.sort_values("depth")["mean_r2"].to_numpy(float)
        ok &= bool(np.all(np.diff(r2) >= 0))
        ours.append(f"{cfg} {r2[0]:.3f}->{r2[-1]:.3f}")
    pre = [f"{c} {PP.S11[(c, 2)][1]:.3f}->{PP.S11[(c, 5)][1]:.3f}" for c in ("component", "scalar")]
    return exact(ok, True, "mean actuator R² non-decreasing in depth 2-5 for both rewards",
                 ours_text="; ".join(ours), theirs_text="; ".join(pre))


register(Claim("rule_fidelity.depth", "S11", "09_rule_fidelity",
               "Calibrated rule fidelity rises smoothly with tree depth from 2 to 5 for both "
               "rewards (the depth-4 choice is not an artifact).",
               "exact ordering of the seed-mean R² (nested trees on the same traces): holds "
               "when it is non-decreasing in depth for both configurations",
               ("S11_depth_sensitivity",), _s11))


# ------------------------------------------------------------------ 10 calibrated PPO
for _key in PP.S8:
    def _s8(T, _key=_key):
        r = row(T.need("S8_calibrated_ppo", "10_calibrated_ppo"), "config", _key,
                "S8_calibrated_ppo")
        return exact(r["status"], PP.S8[_key][3], "rule-floor gate in the calibrated simulator")
    register(Claim(f"calibrated_ppo.{_key.split()[0].lower()}.floor", "S8", "10_calibrated_ppo",
                   f"{_key} clears the rule floor in the calibrated simulator at 500k (PASS).",
                   "categorical: holds when our PASS/FAIL equals the preprint's",
                   ("S8_calibrated_ppo",), _s8))


def _s8_margin(T):
    r = row(T.need("S8_calibrated_ppo", "10_calibrated_ppo"), "config",
            "Component-reward tomato", "S8_calibrated_ppo")
    n = int(float(r["n_seeds"]))
    iv = t_interval(float(r["margin_vs_scalar"]), float(r["margin_sd"]) / np.sqrt(n), n - 1,
                    "seed-paired")
    return direction(iv, float(np.mean(PP.S8_MARGINS)), "component minus scalar native return "
                     "at 500k in the calibrated simulator", comparable=False)


register(Claim("calibrated_ppo.500k_margin", "S8", "10_calibrated_ppo",
               "At 500k steps in the calibrated simulator the component reward's seed-matched "
               "margin over the scalar reward is negative on average (preprint per seed "
               + ", ".join(f"{m:+.3f}" for m in PP.S8_MARGINS) + ").",
               "direction: holds when the 95 % t interval of the seed-paired margin excludes "
               "zero on the preprint's (negative) side", ("S8_calibrated_ppo",), _s8_margin))


def _s9(T):
    t = T.need("S9_calibrated_budget_check", "10_calibrated_ppo")
    per = t[t["seed"].astype(str) != "mean"]["component_minus_scalar"].astype(float)
    return direction(mean_interval(per, "seed-paired"), PP.S9["mean"][2],
                     "component minus scalar native return at 1M", comparable=False)


register(Claim("calibrated_ppo.1m_margin", "S9", "10_calibrated_ppo",
               "At 1M steps the component reward earns more than the scalar reward in the "
               f"calibrated simulator (mean {PP.S9['mean'][2]:+.3f}).",
               "direction: holds when the 95 % t interval of the seed-paired margin excludes "
               "zero on the positive side", ("S9_calibrated_budget_check",), _s9))


#: Artifacts that display the claims of another artifact (a figure of a table's numbers).
SHOWS = {"fig:real_log_bridge": "S13", "fig:rule_fidelity_delta": "tab:rule_fidelity",
         "S5": "tab:rule_fidelity", "fig:co2_bins": "S12", "figS3": "tab:calibration_first_gates",
         "fig:calibration_curve": "tab:calibration_first_gates", "figS2": "S6",
         "tab:calibration_params": "S14"}


# ------------------------------------------------------------------ evaluation
COLUMNS = ["id", "artifact", "notebook", "claim", "preprint", "ours", "verdict", "reason", "rule",
           "source"]


def evaluate(tables_dir: Path, notebook: str | None = None) -> pd.DataFrame:
    """Every registered claim (or those of one notebook) judged on the tables in
    ``tables_dir``; one row per claim with :data:`COLUMNS`."""
    T = Tables(tables_dir)
    rows = []
    for c in REGISTRY.values():
        if notebook and c.notebook != notebook:
            continue
        try:
            v = c.judge(T)
        except Missing as exc:  # a table or row this profile does not make; any other error
            v = Verdict("n/a", "", UNTESTABLE, str(exc))  # inside a judge fails the run
        rows.append({"id": c.id, "artifact": c.artifact, "notebook": c.notebook,
                     "claim": c.claim, "preprint": v.preprint, "ours": v.ours,
                     "verdict": v.verdict, "reason": v.reason, "rule": c.rule,
                     "source": ", ".join(f"tables/{t}.csv" for t in c.tables)})
    out = pd.DataFrame(rows, columns=COLUMNS)
    return out.sort_values("notebook", kind="stable").reset_index(drop=True)


def previous_verdicts(commit: str) -> pd.DataFrame | None:
    """``tables/claims.csv`` as committed at ``commit`` (read with ``git show``), or None when
    the repository's history is not at hand."""
    import io
    import subprocess

    try:
        text = subprocess.run(["git", "show", f"{commit}:tables/claims.csv"], cwd=paths.ROOT,
                              check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return pd.read_csv(io.StringIO(text))


def verdict_moves(previous: pd.DataFrame, current: pd.DataFrame) -> pd.DataFrame:
    """Count of claims by earlier verdict (rows; ``new claim`` for ids registered since) and
    current verdict (columns)."""
    before = previous.set_index("id")["verdict"]
    was = current["id"].map(before).fillna("new claim")
    out = pd.crosstab(was.rename("previous"), current["verdict"].rename("now"))
    cols = [v for v in VERDICTS if v in out.columns]
    return out[cols].reset_index()


def by_artifact(claims: pd.DataFrame) -> pd.DataFrame:
    """One row per artifact: the count of each verdict."""
    g = claims.groupby(["artifact", "notebook"], sort=False)["verdict"]
    out = g.apply(lambda s: ", ".join(f"{n} {v}" for v, n in s.value_counts().items()))
    return out.reset_index(name="verdicts")


def preprint_artifacts(manifest_dirs) -> dict[str, dict]:
    """Preprint artifact id -> {notebook, path} from the manifests (``ext:``, ``gap:`` and
    ``data:`` ids are ours, not the preprint's); the CSV of a table, the PNG of a figure."""
    out: dict[str, dict] = {}
    for d in manifest_dirs:
        for e in read_manifest(d):
            if e["id"].startswith(("ext:", "gap:", "data:")):
                continue
            if e["path"].endswith((".csv", ".png")):
                out.setdefault(e["id"], {"notebook": e["notebook"], "path": e["path"]})
    return out


def _sort_key(aid: str):
    m = re.match(r"^S(\d+)(a?)$", aid)
    return (1, int(m.group(1)), m.group(2)) if m else (0, 0, aid)


def results_markdown(claims: pd.DataFrame, manifest_dirs=None) -> str:
    """The README's results: the verdict counts, then one row per preprint artifact (notebook,
    output file, verdicts of its claims). Every claim with its values and reason is in
    ``tables/claims.csv`` and on the report's claims pages."""
    arts = preprint_artifacts(manifest_dirs or (paths.FIGURES, paths.TABLES))
    counts = claims["verdict"].value_counts()
    lines = [f"**{len(claims)} claims: " + ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS)
             + ".** Each claim with our value, the preprint's, the rule and the reason: "
             "[`tables/claims.csv`](tables/claims.csv) (`glaudit claims`).", "",
             "| preprint artifact | notebook | output | claims judged here |", "|---|---|---|---|"]
    for aid in sorted(arts, key=_sort_key):
        a = arts[aid]
        c = claims[claims["artifact"] == aid]
        via = SHOWS.get(aid, aid)
        if not len(c) and via != aid:
            c = claims[claims["artifact"] == via]
        verdicts = (", ".join(f"{n} {v}" for v, n in c["verdict"].value_counts().items())
                    if len(c) else "none registered (descriptive artifact)")
        if len(c) and via != aid:
            verdicts += f" (the claims of `{via}`)"
        lines.append(f"| `{aid}` | [`{a['notebook']}`](notebooks/{a['notebook']}.ipynb) | "
                     f"[`{a['path']}`]({a['path']}) | {verdicts} |")
    lines += ["", f"{len(arts)} preprint artifacts regenerated."]
    return "\n".join(lines)


README_START = "<!-- results:start (generated by glaudit.claims from tables/; do not edit) -->"
README_END = "<!-- results:end -->"


def readme_block(text: str) -> str | None:
    """The generated results block of a README text (between the markers), or None."""
    if README_START not in text or README_END not in text:
        return None
    return text.split(README_START, 1)[1].split(README_END, 1)[0].strip("\n")


def update_readme(path: Path, claims: pd.DataFrame) -> bool:
    """Rewrite the README's results block from ``claims``; True when it changed."""
    path = Path(path)
    text = path.read_text()
    if readme_block(text) is None:
        raise ValueError(f"{path}: no results block ({README_START} ... {README_END})")
    new_block = results_markdown(claims)
    if readme_block(text) == new_block:
        return False
    head, rest = text.split(README_START, 1)
    tail = rest.split(README_END, 1)[1]
    out = f"{head}{README_START}\n{new_block}\n{README_END}{tail}"
    atomic_write(path, lambda p: p.write_text(out))
    return True
