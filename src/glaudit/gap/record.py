"""The diagnosis of one window as a record: what :func:`glaudit.gap.diagnose.diagnose`
returns, what ``diagnosis.json`` holds (:meth:`Diagnosis.to_json`, same fields and order) and
what the CLI, notebook 11, the benchmark and the studies read by attribute
(:meth:`Diagnosis.from_json` for a written or cached one). ``discovered`` is filled by the
stage after the verdict (:mod:`glaudit.gap.discover`), which the engine's cache does not hold:
a cached diagnosis has it ``None``."""
from __future__ import annotations

from dataclasses import MISSING, asdict, dataclass, fields

from glaudit.errors import ConfigError
from glaudit.runcache import jsonable


@dataclass
class Verdict:
    """The answer: which effect (or ``unexplained`` / ``none``), where the gap lies, how far
    the held-out gap shrinks, and the effects the window cannot tell apart."""

    effect: str
    where: dict                    # the gap map's first cell (channel, regime, share, ...)
    shrinkage: float               # 1 − J_after / J_before, held-out half
    explained_above_noise: float   # (J_before − J_after) / (J_before − J_noise)
    ambiguous: list                # two alternatives neither half can tell apart
    aliases: list                  # effects moving the simulation like the named one
    beyond_bounds: list            # selected effects fitted at a bound: which way, how far;
    #                                under the cross-fit whether the other half's fit is
    #                                at the same bound (replicated: beyond the library)
    input_problems: list           # inputs whose energy closure fails (verdict input_problem)


@dataclass
class Candidate:
    """One library effect fitted alone on the scoring half and judged on the held-out one."""

    rank: int
    effect: str
    units: str
    magnitude: float | None
    default: float
    heldout_J: float | None
    heldout_shrinkage: float | None
    ci_low: float | None
    ci_high: float | None
    signature_similarity: float
    supported: bool
    family_p: float | None
    family_shrinkage: float | None
    evaluations: int
    solver_failures: int
    best_cells: list               # its three best (channel, regime) cells
    at_bound: str | None           # "low" / "high": fitted at that end of its prior range
    ranked_on: str = "heldout"     # the half it was ranked and selected on (Settings.select_on)
    selection_shrinkage: float | None = None  # its shrinkage there (in-sample on "scoring")
    selection_ci_low: float | None = None
    selection_ci_high: float | None = None


@dataclass
class Selected:
    """An effect of the forward selection, at its jointly fitted magnitude."""

    effect: str
    magnitude: float
    units: str
    at_bound: str | None           # "low" / "high": fitted at that end of its prior range


@dataclass
class Diagnosis:
    """Everything ``diagnosis.json`` holds (units in each part's doc and in ``settings``)."""

    context: str
    window: dict                   # start, end, split_time, hours
    inputs: dict                   # the replay's inputs (glaudit.data.grounding), baseline
    gap_map: list                  # rows of glaudit.gap.cells.cell_table
    channels: list                 # bias / amplitude / phase per channel
    input_tracking: list           # replayed vs logged inputs
    noise: dict                    # sd, J_noise, gap_exceeds_noise, family_test
    candidates: list[Candidate]
    selected: list[Selected]
    support: str                   # why the first effect is (or no effect is) supported
    tie_break: dict | None
    verdict: Verdict
    identifiability: list          # other supported candidates against the named one
    heldout_J: dict                # before, after
    shrinkage: dict                # per channel and per cell
    settings: dict
    solver_failures: int
    commit: str
    versions: dict
    judge: dict | None = None       # the held-out half's judgement of the selection
    discovered: dict | None = None  # glaudit.gap.discover: a term outside the library, or why not
    energy_gate: dict | None = None  # glaudit.gap.energy: what the logged energy lets through

    def to_json(self) -> dict:
        """The content of ``diagnosis.json`` (plain types; NaN and infinities as null)."""
        return jsonable(asdict(self))

    @classmethod
    def from_json(cls, obj: dict, source: str = "diagnosis.json") -> Diagnosis:
        """The record of a written or cached ``diagnosis.json``; a file with missing or unknown
        fields is refused, naming them."""
        _check_fields(cls, obj, source)
        parts = dict(obj)
        parts["candidates"] = [_build(Candidate, c, f"{source}: candidates")
                               for c in obj["candidates"]]
        parts["selected"] = [_build(Selected, s, f"{source}: selected") for s in obj["selected"]]
        parts["verdict"] = _build(Verdict, obj["verdict"], f"{source}: verdict")
        return cls(**parts)

    @property
    def selected_values(self) -> dict:
        """effect -> magnitude of the selection, in its order."""
        return {s.effect: s.magnitude for s in self.selected}

    def candidate(self, effect: str) -> Candidate:
        """The candidate row of one effect."""
        for c in self.candidates:
            if c.effect == effect:
                return c
        raise KeyError(effect)


def _check_fields(cls, obj, source: str) -> None:
    if not isinstance(obj, dict):
        raise ConfigError(f"{source}: expected a JSON object, found {type(obj).__name__}")
    names = [f.name for f in fields(cls)]
    required = [f.name for f in fields(cls)
                if f.default is MISSING and f.default_factory is MISSING]
    missing = [n for n in required if n not in obj]
    unknown = [k for k in obj if k not in names]
    if missing or unknown:
        raise ConfigError(f"{source}: not a diagnosis record of this glaudit version "
                          f"(missing fields: {', '.join(missing) or '-'}; unknown fields: "
                          f"{', '.join(unknown) or '-'})")


def _build(cls, obj, source: str):
    _check_fields(cls, obj, source)
    return cls(**obj)
