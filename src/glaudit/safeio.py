"""Writes that never destroy, defined once for the whole package.

* :func:`atomic_write` / :func:`atomic_write_text` — a file is written to a temporary file in
  its folder and moved onto the target only when complete;
* :func:`output_directory` — a directory is built beside its target and renamed into place only
  when complete; an existing non-empty target is refused unless ``force``.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from glaudit.errors import ConfigError


def atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)`` and move the result onto ``path`` only when it succeeded (the
    file gets the usual permissions, not mkstemp's 0600)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    atomic_write(path, lambda p: p.write_text(text))


def atomic_copy(src: Path, dst: Path) -> None:
    """Copy ``src`` to ``dst`` atomically (see :func:`atomic_write`)."""
    atomic_write(dst, lambda p: shutil.copyfile(src, p))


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
