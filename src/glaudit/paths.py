"""The project's paths in one place (showyourwork's ``paths`` module)."""
from __future__ import annotations

import os
from pathlib import Path

#: Repository root when run from a checkout (``src/glaudit`` lives two levels below it).
ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
FIGURES = ROOT / "figures"
TABLES = ROOT / "tables"
BUILD = ROOT / "build"
DATA = ROOT / "data"


def cache_dir() -> Path:
    """Download cache: ``$GLAUDIT_CACHE`` or the user cache folder (never inside the repo's git)."""
    env = os.environ.get("GLAUDIT_CACHE")
    if env:
        return Path(env).expanduser()
    import pooch

    return Path(pooch.os_cache("glaudit"))


RUNS = ROOT / "runs"


def run_cache_dir() -> Path:
    """The run cache (:mod:`glaudit.runcache`: PPO runs, calibration searches, diagnoses):
    ``$GLAUDIT_RUNS`` or ``runs/`` at the top of the checkout (generated, never inside data/)."""
    env = os.environ.get("GLAUDIT_RUNS")
    return Path(env).expanduser() if env else RUNS
