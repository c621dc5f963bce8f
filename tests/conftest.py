"""Shared fixtures. Tests that read the real AGC files use the mirror named by
``$GLAUDIT_AGC_MIRROR`` (CI: ``../shared/data/agc``); without one they are skipped, unless
``GLAUDIT_REQUIRE_MIRROR=1`` (set by ``.ci/run``) turns the absence into a failure."""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load_script(relpath: str):
    """The module of a script of the repository that is not in the package (a benchmark or a
    tool), e.g. ``load_script("benchmarks/gap_discovery.py")``; registered in ``sys.modules``
    under its file's stem, because dataclasses look their module up."""
    import importlib.util
    import sys

    path = ROOT / relpath
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = mod
    spec.loader.exec_module(mod)
    return mod


def _mirror_path() -> Path | None:
    env = os.environ.get("GLAUDIT_AGC_MIRROR")
    if env:
        return Path(env)
    guess = ROOT.parent / "shared" / "data" / "agc"
    return guess if guess.is_dir() else None


@pytest.fixture(scope="session")
def mirror() -> Path:
    p = _mirror_path()
    if p is None or not p.is_dir():
        if os.environ.get("GLAUDIT_REQUIRE_MIRROR") == "1":
            pytest.fail("GLAUDIT_REQUIRE_MIRROR=1 but no AGC mirror found (set GLAUDIT_AGC_MIRROR)")
        pytest.skip("no AGC mirror (set GLAUDIT_AGC_MIRROR)")
    return p


@pytest.fixture(scope="session")
def store(mirror):
    from glaudit.data.store import open_store

    return open_store(mirror)


def tree_digest(root: Path) -> str:
    """sha256 over every file's path and bytes under ``root`` (to prove nothing changed)."""
    h = hashlib.sha256()
    for p in sorted(Path(root).rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def link_mirror(mirror: Path, dst: Path, skip: tuple[str, ...] = ()) -> Path:
    """A private mirror made of symlinks to the real files (cheap, leaves the original alone)."""
    for p in mirror.rglob("*"):
        if p.is_file():
            rel = p.relative_to(mirror)
            if str(rel) in skip:
                continue
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            (dst / rel).symlink_to(p)
    return dst


@pytest.fixture(scope="session")
def smoke_build(mirror, tmp_path_factory):
    """Every notebook executed once under the smoke profile (runs in a private cache); the
    build root, holding ``smoke/notebooks``, ``smoke/figures`` and ``smoke/tables``."""
    from glaudit import reproduce

    root = tmp_path_factory.mktemp("smoke")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GLAUDIT_AGC_MIRROR", str(mirror))
        mp.setenv("GLAUDIT_RUNS", str(root / "runs"))
        done = reproduce.run("smoke", build_root=root, log=lambda *_: None)
    return root, done
