"""Names of the gap engine's variants, for the benchmarks' tables: an engine is the
:class:`glaudit.gap.settings.Settings` that decide how it selects (``select_on``) and whether
the logged energy gates the candidates (``energy_gate``). A run under the default engine
writes the unsuffixed tables (``gap:real_withheld``, ``gap:benchmark_pooled``); another
engine's run never replaces them and writes tables with its :func:`name`. A benchmark split's
own tables belong to the engine it was reported with (:func:`declared`)."""
from __future__ import annotations

from glaudit.gap.settings import Settings

#: The engine the benchmark's current reported split was declared with (before any of its
#: cases ran): cross-fitted selection with the energy gate, the default engine since.
REPORTED_ENGINE = {"select_on": "crossfit", "energy_gate": True}
#: The engine that ranks and selects on the scoring half only, without the gate: the default
#: engine until the cross-fit with the gate replaced it, and the one development_9 and
#: development_10 were reported with (their own tables are its).
SCORING_ENGINE = {"select_on": "scoring", "energy_gate": False}


def engine_of(settings: Settings) -> dict:
    """The choices that name an engine."""
    return {"select_on": settings.select_on, "energy_gate": settings.energy_gate}


def name(settings: Settings) -> str:
    """The engine's table suffix whatever the default: ``_<select_on>``, with ``_energy``
    under the energy gate (``_scoring``, ``_crossfit``, ``_crossfit_energy``)."""
    return f"_{settings.select_on}" + ("_energy" if settings.energy_gate else "")


def suffix(settings: Settings) -> str:
    """``""`` for the default engine, else its :func:`name`."""
    return "" if engine_of(settings) == engine_of(Settings()) else name(settings)


def declared(split: str) -> dict:
    """The engine whose run writes a benchmark split's own tables (the twin benchmark's and
    the discovery benchmark's): the reported splits' (``reported``, ``reported_2``) is
    :data:`REPORTED_ENGINE`; every
    earlier split's tables were last written by :data:`SCORING_ENGINE`."""
    return REPORTED_ENGINE if split in ("reported", "reported_2") else SCORING_ENGINE


def split_suffix(split: str, settings: Settings, declared_with: dict | None = None) -> str:
    """``""`` when ``settings`` run the engine ``split`` was declared with (its own tables;
    :func:`declared` unless the benchmark says ``declared_with``), else the engine's
    :func:`name`: another engine's run never replaces a split's tables."""
    engine = declared(split) if declared_with is None else declared_with
    return "" if engine_of(settings) == engine else name(settings)


def words(settings: Settings) -> str:
    """The engine in a caption's words: ``select_on <how>``, with ``, energy gate``."""
    return f"select_on {settings.select_on}" + (", energy gate" if settings.energy_gate else "")


def label(settings: Settings) -> str:
    """A caption's words for an engine other than the default (``""`` for the default)."""
    return f" ({words(settings)})" if suffix(settings) else ""


def with_engine(settings: Settings, engine: dict) -> Settings:
    """``settings`` under another engine."""
    from dataclasses import replace

    return replace(settings, **engine)
