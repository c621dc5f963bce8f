"""Downloading one registered raw AGC file or a record's archive with pooch (checksummed).

Every file except AGC2's comes from the public repository blob the mirror was copied from,
pinned by commit and checked against the registry's sha256; AGC2 comes from its official 7z
archive (MD5-checked, extracted with py7zr). A download that is interrupted or whose bytes do
not match leaves nothing behind that could pass verification (pooch writes to a temporary file
and moves it in place only after the hash matched). This module knows the registry, not the
store: :class:`glaudit.data.store.DataStore` calls :func:`fetch_file` for a file missing from
its cache, and :func:`glaudit.data.fetch.fetch` fills a whole store.
"""
from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import pooch

from glaudit.data.registry import RECORDS, RawFile, files_of, verify
from glaudit.errors import ChecksumError, MissingFileError
from glaudit.safeio import atomic_copy

log = logging.getLogger(__name__)


def _retrieve(url: str, known_hash: str | None, target: Path, progress: bool) -> Path:
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        out = pooch.retrieve(url, known_hash=known_hash, fname=target.name, path=target.parent,
                             progressbar=progress)
    except ValueError as exc:  # pooch's hash mismatch
        raise ChecksumError(url, f"downloaded bytes rejected: {exc}") from exc
    except Exception as exc:  # network errors, interrupted transfers, HTTP errors
        raise MissingFileError(url, f"download failed ({type(exc).__name__}: {exc})") from exc
    return Path(out)


def fetch_file(entry: RawFile, cache_root: Path, *, base_url: str | None = None,
               progress: bool = False) -> Path:
    """Download one registered file into ``cache_root/<path>`` and verify it.

    ``base_url`` replaces the official location with ``<base_url>/<path>`` (a mirror served
    over HTTP, as in the tests).
    """
    url = f"{base_url.rstrip('/')}/{entry.path}" if base_url else entry.url
    if url is None:
        raise MissingFileError(entry.path, "no public per-file location is known; fetch the "
                                           "record's archive or use a mirror (--source DIR)")
    known = f"sha256:{entry.sha256}" if entry.sha256 else None
    target = Path(cache_root) / entry.path
    out = _retrieve(url, known, target, progress)
    try:
        verify(out, entry)  # size and git-blob checks pooch cannot do
    except ChecksumError:
        out.unlink(missing_ok=True)
        raise
    return out


def fetch_archive(dataset: str, cache_root: Path, *, url: str | None = None,
                  progress: bool = True) -> list[Path]:
    """Download a record's official archive (AGC2 7z), extract and verify its registered files."""
    rec = RECORDS[dataset]
    url = url or rec.archive_url
    if not url:
        raise MissingFileError(rec.archive or dataset, "no download URL is known for this "
                                                       "record's archive")
    known = f"md5:{rec.archive_md5}" if rec.archive_md5 else (
        f"sha256:{rec.archive_sha256}" if rec.archive_sha256 else None)
    archive = _retrieve(url, known, Path(cache_root) / "archives" / rec.archive, progress)
    return extract_archive(archive, dataset, cache_root)


def extract_archive(archive: Path, dataset: str, cache_root: Path) -> list[Path]:
    """Move each registered file found in a 7z/zip archive into the cache, verified."""
    out, absent = [], []
    Path(cache_root).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=cache_root) as tmp:
        if archive.suffix == ".7z":
            import py7zr

            with py7zr.SevenZipFile(archive) as z:
                names = z.getnames()
                z.extractall(path=tmp)
        else:
            import zipfile

            with zipfile.ZipFile(archive) as z:
                names = z.namelist()
                z.extractall(tmp)
        norm = {n.replace("\\", "/"): n for n in names}
        for entry in files_of(dataset):
            member = entry.archive_member
            if member is None:
                continue
            hits = [n for n in norm if n == member or n.endswith("/" + member)]
            if not hits:
                if not entry.optional:
                    absent.append(member)
                continue
            src = Path(tmp) / norm[hits[0]]
            try:
                verify(src, entry)
            except ChecksumError as exc:
                raise ChecksumError(archive, f"archive member {member}: {exc.problem}") from exc
            dst = Path(cache_root) / entry.path
            atomic_copy(src, dst)
            out.append(dst)
    if absent:
        log.warning("%s lacks %d registered file(s): %s", archive.name, len(absent),
                    ", ".join(absent))
    return out
