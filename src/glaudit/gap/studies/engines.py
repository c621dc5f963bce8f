"""Names of the gap engine's variants, for the benchmarks' tables: an engine is the
:class:`glaudit.gap.settings.Settings` that decide how it selects (``select_on``) and whether
the logged energy gates the candidates (``energy_gate``). A run under the default engine
writes a split's own tables; another engine's run never replaces them and writes tables with
its suffix."""
from __future__ import annotations

from glaudit.gap.settings import Settings

#: The engine the benchmark's current reported split was declared with (before any of its
#: cases ran): cross-fitted selection with the energy gate.
REPORTED_ENGINE = {"select_on": "crossfit", "energy_gate": True}


def engine_of(settings: Settings) -> dict:
    """The choices that name an engine."""
    return {"select_on": settings.select_on, "energy_gate": settings.energy_gate}


def suffix(settings: Settings) -> str:
    """``""`` for the default engine; else ``_<select_on>``, with ``_energy`` under the energy
    gate (``_crossfit``, ``_crossfit_energy``, ``_scoring_energy``)."""
    if engine_of(settings) == engine_of(Settings()):
        return ""
    return f"_{settings.select_on}" + ("_energy" if settings.energy_gate else "")


def label(settings: Settings) -> str:
    """A caption's words for an engine other than the default (``""`` for the default)."""
    if not suffix(settings):
        return ""
    return (f" (select_on {settings.select_on}"
            + (", energy gate" if settings.energy_gate else "") + ")")


def with_engine(settings: Settings, engine: dict) -> Settings:
    """``settings`` under another engine."""
    from dataclasses import replace

    return replace(settings, **engine)
