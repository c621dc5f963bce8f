"""Provenance of cached and written results: the code that made them, the commit and the
library versions. One place, so that every cache key and record states the same facts."""
from __future__ import annotations

import hashlib

from glaudit import paths

PACKAGE = paths.ROOT / "src" / "glaudit"
LIBRARIES = ("glaudit", "gl-gym", "casadi", "numpy", "scipy", "pandas", "joblib")


def source_fingerprint(files: tuple[str, ...]) -> str:
    """sha256 (12 hex) over the bytes of package source files (paths below ``src/glaudit``):
    a cache keyed by it cannot serve a result that other code would compute differently."""
    h = hashlib.sha256()
    for name in files:
        h.update(name.encode())
        h.update((PACKAGE / name).read_bytes())
    return h.hexdigest()[:12]


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def record() -> dict:
    """``{"commit": ..., "versions": {...}}`` for a result written now."""
    from glaudit.reproduce import commit_id

    return {"commit": commit_id(), "versions": versions()}
