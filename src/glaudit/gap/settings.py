"""Every choice of the gap diagnosis, in one record (written into ``diagnosis.json``). The
thresholds were fixed on the tuning twins of ``benchmarks/gap_benchmark.py`` before its
reported run; :mod:`glaudit.gap.diagnose` says what each one decides."""
from __future__ import annotations

from dataclasses import asdict, dataclass

from glaudit.errors import ConfigError

#: Where the diagnosis ranks and selects its candidates. ``scoring``: on the half it fits on,
#: so that the held-out half only judges what was selected (:mod:`glaudit.gap.diagnose`);
#: ``heldout``: ranked, selected and judged on the held-out half (the engine before issue 34,
#: kept to compare the two on the benchmark's twins); ``crossfit``: both ways (selected on the
#: scoring half and judged on the held-out one, and the reverse), an effect named on its
#: cross-fitted shrinkage over the whole window (:func:`glaudit.gap.diagnose.crossfit_judge`).
SELECT_ON = ("scoring", "heldout", "crossfit")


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
    select_on: str = "crossfit"   # where candidates are ranked and selected: "crossfit" (each
    #                               half selects, the other judges; judged out of fold),
    #                               "scoring" (the held-out half only judges) or "heldout"
    energy_gate: bool = True      # a candidate must put in the logged daily energy to lead
    #                               (glaudit.gap.energy); the verdict's input problems are the
    #                               selection's energy closure, not the default replay's
    n_jobs: int | None = None     # how, not what: left out of :meth:`identity`

    def __post_init__(self):
        if self.select_on not in SELECT_ON:
            raise ConfigError(f"select_on must be one of {SELECT_ON}, not {self.select_on!r}")

    def identity(self) -> dict:
        """The settings a result depends on (all but ``n_jobs``, which changes only how fast it
        is computed): what cache keys hash."""
        d = asdict(self)
        d.pop("n_jobs")
        return d
