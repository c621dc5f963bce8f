"""Obtain and verify the raw AGC files of a store: verify a mirror in place, or download into
the cache from the official records (:mod:`glaudit.data.download` does one file or archive).
"""
from __future__ import annotations

import logging
from pathlib import Path

from glaudit.data.download import extract_archive, fetch_archive, fetch_file
from glaudit.data.registry import RECORDS, files_of
from glaudit.data.store import DataStore, FileStatus, open_store
from glaudit.errors import DataError

log = logging.getLogger(__name__)


def fetch(source: str | Path | None = None, *, datasets: list[str] | None = None,
          cache: str | Path | None = None, base_url: str | None = None,
          progress: bool = True) -> tuple[DataStore, list[FileStatus]]:
    """Obtain and verify the raw AGC files; return the store and each file's status.

    With ``source`` (or ``$GLAUDIT_AGC_MIRROR``) the mirror is verified in place and nothing is
    copied. Otherwise files are downloaded into the cache: AGC2 from its official archive (unless
    ``base_url`` serves the files one by one), the rest from their pinned repository blobs.
    Optional files that cannot be had are reported, not fatal.
    """
    # an explicit cache or download location means: download, even if a mirror is configured
    explicit_download = source is None and (cache is not None or base_url is not None)
    store = open_store(source, cache=cache, base_url=base_url, use_env=not explicit_download)
    datasets = datasets or list(RECORDS)
    if store.origin == "cache":
        from tqdm.auto import tqdm

        for ds in datasets:
            rec = RECORDS[ds]
            if rec.archive_url and base_url is None:
                try:
                    fetch_archive(ds, store.root, progress=progress)
                except DataError as exc:
                    log.warning("archive of %s not fetched (%s); trying single files", ds, exc)
            todo = [f for f in files_of(ds) if not store.has(f.path)]
            for entry in tqdm(todo, desc=f"fetch {ds}", disable=not progress or not todo):
                try:
                    fetch_file(entry, store.root, base_url=base_url)
                except DataError as exc:
                    log.log(logging.INFO if entry.optional else logging.WARNING, "%s", exc)
    return store, store.check(datasets)


__all__ = ["fetch", "fetch_file", "fetch_archive", "extract_archive"]
