"""Writes that never destroy: an output directory is built beside its target and renamed into
place only when complete; an existing non-empty target is refused unless ``force``."""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from glaudit.errors import ConfigError


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


@contextmanager
def output_directory(target: str | Path, *, force: bool = False, inputs=()):
    """Yield a fresh temporary directory; on success it becomes ``target`` (an old ``target``
    is replaced only with ``force``). On any error or interrupt nothing is left behind."""
    target = Path(target)
    for src in inputs:
        src = Path(src)
        if _same(src, target) or target.resolve() in src.resolve().parents:
            raise ConfigError(f"output directory {target} is (or holds) the input {src}; "
                              "choose another --out")
    if target.exists() and not target.is_dir():
        raise ConfigError(f"output {target} exists and is not a directory")
    if target.is_dir() and any(target.iterdir()) and not force:
        raise ConfigError(f"output directory {target} is not empty; choose another --out or "
                          "pass --force to replace it")
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.part-"))
    except OSError as exc:
        raise ConfigError(f"cannot write output directory {target}: {exc.strerror or exc}") \
            from None
    try:
        yield tmp
        if target.exists():
            old = parent / f".{target.name}.old-{os.getpid()}"
            target.rename(old)
            tmp.rename(target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
