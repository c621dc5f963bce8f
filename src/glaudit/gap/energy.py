"""The energy gate (``Settings.energy_gate``): a logged daily energy is a measurement the climate
fit never sees, so a candidate effect must put in the energy the greenhouse logged before it
may explain its climate.

Where a log measures daily lamp electricity or heating energy (grounded inputs,
:mod:`glaudit.data.grounding`), each candidate is replayed at the magnitude fitted for it and
its energy closure computed (:func:`glaudit.gap.window.energy_closure`: the relative error of
the window's summed daily energy, (replayed − logged) / logged, per logged input). Then:

* **lead** — the candidates that may be the first effect: those whose replay closes every
  logged input (``|error| <= CLOSURE_LIMIT``); when none does, those that leave no input worse
  than the default replay (:func:`no_worse`).
* **join** — the candidates that may be added by forward selection: those no worse than the
  default on every input.

A replay that ventilates too little loses too little heat and burns too little gas: the default
replay's heating closure fails although every logged input is right. An effect that restores
the ventilation closes it; a sensor offset, which changes no energy, cannot. The verdict's
input problems are then the *selection's* closure (:func:`selection_problems`), not the default
replay's: a window is an ``input_problem`` only when what is selected still does not put in the
logged energy. A window that logs no daily energy passes every candidate (no gate).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from glaudit.data.contract import Context
from glaudit.executor import parallel_map
from glaudit.gap.fitting import evaluate
from glaudit.gap.window import CLOSURE_LIMIT, energy_closure

#: Slack on the comparison with the default replay's error (relative, round-off of the sums).
TOLERANCE = 1e-6

RULE = (f"lead: the candidates whose replay, at their fitted magnitude, closes every logged "
        f"daily energy (|replayed - logged| / logged <= {CLOSURE_LIMIT}); when none does, those "
        "no worse than the default replay on every input. join (forward selection): those no "
        "worse than the default replay on every input.")


def replay_closure(ctx: Context, fp: str, values: dict) -> dict:
    """``input -> relative error`` of the window's summed daily energy in the replay of
    ``ctx`` with effects at ``values`` (effect units); empty when the window logs no daily
    energy or the replay fails."""
    res = evaluate(ctx, fp, values)
    return {r["input"]: r["relative_error"] for r in energy_closure(ctx, res)}


def closes(errors: dict, inputs) -> bool:
    """Every one of ``inputs`` is in ``errors`` and within :data:`CLOSURE_LIMIT`."""
    return all(i in errors and errors[i] is not None and abs(errors[i]) <= CLOSURE_LIMIT
               for i in inputs)


def no_worse(errors: dict, default: dict) -> bool:
    """On every input the default replay closes or fails, ``errors`` is within the larger of
    :data:`CLOSURE_LIMIT` and the default's own error: the candidate leaves no closure worse
    than the default replay does (a failed replay is worse)."""
    return all(i in errors and errors[i] is not None
               and abs(errors[i]) <= max(CLOSURE_LIMIT, abs(d)) + TOLERANCE
               for i, d in default.items())


@dataclass
class Gate:
    """What the energy gate lets through: the default replay's closure errors, each
    candidate's (effect -> input -> relative error), the effects that may lead and join."""

    default: dict
    errors: dict
    lead: list
    join: list
    rule: str = RULE
    closing: list = field(default_factory=list)   # candidates that close every input

    @property
    def failing(self) -> list[str]:
        """The logged inputs whose closure the default replay fails."""
        return [i for i, e in self.default.items() if abs(e) > CLOSURE_LIMIT]

    def record(self) -> dict:
        """The gate for ``diagnosis.json``."""
        return {"rule": self.rule, "limit": CLOSURE_LIMIT, "default": self.default,
                "failing": self.failing, "candidates": self.errors, "closing": self.closing,
                "lead": self.lead, "join": self.join}


def decide(default: dict, errors: dict, order: list[str]) -> Gate:
    """The gate of a window from the default replay's closure errors and each candidate's
    (``order``: the candidates best first, which the lists keep)."""
    inputs = list(default)
    closing = [e for e in order if closes(errors.get(e, {}), inputs)]
    join = [e for e in order if no_worse(errors.get(e, {}), default)]
    return Gate(default, {e: errors.get(e, {}) for e in order}, closing or list(join), join,
                closing=closing)


def gate(ctx: Context, fp: str, judged: list, n_jobs=None, progress: bool = False
         ) -> Gate | None:
    """The energy gate over the candidates ``judged`` (best first, each with its fitted
    ``values``); ``None`` when the window logs no daily energy (every candidate passes)."""
    default = replay_closure(ctx, fp, {})
    if not default:
        return None
    order = [c.effect for c in judged]
    fitted = [c for c in judged if c.sim is not None]
    got = parallel_map(replay_closure, [(ctx, fp, dict(c.values)) for c in fitted],
                       n_jobs=n_jobs, desc="energy closure", progress=progress)
    return decide(default, {c.effect: e for c, e in zip(fitted, got)}, order)


def selection_problems(ctx: Context, fp: str, selected: dict, g: Gate | None,
                       default_problems: list[str]) -> list[str]:
    """The logged inputs whose closure the *selection* fails: the default replay's problems
    when there is no gate or nothing is selected, else those of the replay with the selected
    effects at their magnitudes."""
    if g is None or not selected:
        return list(default_problems)
    errors = replay_closure(ctx, fp, dict(selected))
    return [i for i in g.default if not closes(errors, [i])]
