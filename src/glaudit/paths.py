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


def run_cache_dir() -> Path:
    """Content-addressed cache of expensive runs (PPO, calibration): ``$GLAUDIT_RUNS`` or data/runs."""
    env = os.environ.get("GLAUDIT_RUNS")
    return Path(env).expanduser() if env else DATA / "runs"
