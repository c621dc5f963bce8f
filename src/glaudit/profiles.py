"""Run profiles, defined in one place.

``smoke`` is what CI runs: every notebook end to end in minutes, outputs under
``build/smoke/``. ``paper`` uses the preprint's budgets and writes the committed
``figures/`` and ``tables/``. A notebook's parameters are the profile's ``common`` values
updated with its own entry in ``notebooks``; papermill injects them into the notebook's
``parameters`` cell.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from glaudit.errors import ConfigError


@dataclass(frozen=True)
class Profile:
    name: str
    description: str
    writes_repo_outputs: bool
    common: dict = field(default_factory=dict)
    notebooks: dict[str, dict] = field(default_factory=dict)
    expected_minutes: str = ""

    def parameters(self, notebook: str) -> dict:
        """Parameters for one notebook (file stem, e.g. ``00_data``)."""
        return {**self.common, **self.notebooks.get(notebook, {})}


PROFILES: dict[str, Profile] = {
    "smoke": Profile(
        name="smoke",
        description="CI: every notebook end to end with tiny budgets (outputs in build/smoke)",
        writes_repo_outputs=False,
        expected_minutes="about 2 on 2 cores",
        common={"seed": 0},
        notebooks={
            "00_data": {"max_windows": 1, "coverage_freq": "1D"},
        },
    ),
    "paper": Profile(
        name="paper",
        description="the preprint's budgets; writes figures/ and tables/",
        writes_repo_outputs=True,
        expected_minutes="about 2 for 00_data (later notebooks: hours of PPO training)",
        common={"seed": 0},
        notebooks={
            "00_data": {"max_windows": 1, "coverage_freq": "1D"},
        },
    ),
}


def get_profile(name: str) -> Profile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ConfigError(f"unknown profile {name!r}; known: {list(PROFILES)}") from None
