"""Registry of the official AGC records and of every raw file glaudit reads.

Each raw file is known by its path relative to a dataset root laid out like the mirror
(``agc1/<team>/Greenhouse_climate.csv``, ``agc2/Weather/Weather.csv`` ...), its expected
sha256 and size, and where its bytes can be had: the official archive (AGC2) and the public
repository blob at a pinned commit that the mirror was copied from (``registry.json``, built by
``tools/build_registry.py`` from the mirror's MANIFEST.json and SOURCES.md).

Files the official archive holds but the mirror lacks (five AGC2 teams' ``GreenhouseClimate.csv``,
AGC1 ``AiCU/vip.csv``) are registered as *optional* with their git blob id, so a copy that
appears later is verified and picked up automatically.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

from glaudit.errors import ChecksumError, ConfigError


@dataclass(frozen=True)
class Record:
    """One official AGC data record (a 4TU.ResearchData deposit)."""

    dataset: str
    title: str
    crop: str
    season: str
    doi: str | None
    landing_url: str
    archive: str | None = None
    archive_url: str | None = None
    archive_md5: str | None = None
    archive_sha256: str | None = None
    archive_bytes: int | None = None
    licence: str = "unknown"
    notes: str = ""


RECORDS: dict[str, Record] = {
    "agc1": Record(
        dataset="agc1",
        title="Autonomous Greenhouse Challenge, first edition (2018)",
        crop="cucumber", season="2018-08-14 .. 2018-12-07", doi=None,
        landing_url="https://data.4tu.nl/repository/uuid:e4987a7b-04dd-4c89-9b18-883aad30ba9a",
        notes="Archive name and checksum unknown; files are fetched from CEAOD/Data, which keeps "
              "WUR's original format. meteo.csv has lost its time of day.",
    ),
    "agc2": Record(
        dataset="agc2",
        title="Autonomous Greenhouse Challenge, Second Edition (2019)",
        crop="cherry_tomato", season="2019-12-16 .. 2020-05-30",
        doi="10.4121/uuid:88d22c60-21b3-4ea8-90db-20249a5be2a7",
        landing_url="https://doi.org/10.4121/uuid:88d22c60-21b3-4ea8-90db-20249a5be2a7",
        archive="AutonomousGreenhouseChallenge_edition2.7z",
        archive_url="https://ndownloader.figshare.com/files/24757220",
        archive_md5="2a0c7f3332881caef54ca8f4dc60c9a3",
        archive_sha256="b889e9ab1663fe3b8a90a3dab71d4340a6ecd49492532c43784cc82d799708ca",
        archive_bytes=8418715, licence="CC0-1.0 (as recorded by third parties)",
        notes="figshare article 12764777 version 2; 7z with 45 files.",
    ),
    "agc3": Record(
        dataset="agc3",
        title="International Autonomous Greenhouse Challenge, 3rd edition (2022, lettuce), "
              "Koidra-processed release",
        crop="lettuce", season="2022-02-01 .. 2022-03-21 and 2022-05-02 .. 2022-06-17", doi=None,
        landing_url="https://github.com/CEAOD/Data/tree/589e83769e653e69d1551f5aafbf5f1fac16819e"
                    "/GH_Lettuce",
        licence="MIT (Koidra Tech Inc.)",
        notes="No 4TU record for WUR's own AGC3 release was identified.",
    ),
    "agc4": Record(
        dataset="agc4",
        title="4th Autonomous Greenhouse Challenge: Dwarf Tomato Timeseries and Images",
        crop="tomato", season="2024-09-03 .. 2024-11-21",
        doi="10.4121/fa102772-32db-4b30-bace-12f2016722ce",
        landing_url="https://doi.org/10.4121/fa102772-32db-4b30-bace-12f2016722ce",
        archive="autonomous_greenhouse_challenge4_timeseries.zip",
        archive_sha256="19bfddf994ffeeb6eff8c20da14af8ae09956d23d7c6d85d7e5aa017cff3f7b1",
        archive_bytes=6014133, licence="CC BY 4.0 (unverified)",
        notes="Download URL of the timeseries zip unknown: put the extracted compartment tables "
              "under agc4/ in a mirror. Only two derived files are registered.",
    ),
}


@dataclass(frozen=True)
class RawFile:
    """One raw file: expected bytes and where to get them."""

    path: str
    dataset: str
    kind: str
    sha256: str | None = None
    bytes: int | None = None
    git_blob: str | None = None
    blob: dict | None = field(default=None, hash=False, compare=False)
    optional: bool = False

    @property
    def url(self) -> str | None:
        """Raw URL of the repository blob at its pinned commit (None if not published)."""
        if not self.blob:
            return None
        return (f"https://raw.githubusercontent.com/{self.blob['repo']}/{self.blob['commit']}/"
                f"{self.blob['path']}")

    @property
    def archive_member(self) -> str | None:
        """Path of this file inside its record's official archive, if it has one."""
        if self.dataset == "agc2" and not self.path.startswith("agc2/derived_"):
            return self.path.split("/", 1)[1]
        return None


# Files of the official AGC2 archive (and the AGC1 vip of AiCU) that the mirror lacks,
# with the git blob id of the official (CRLF) bytes from SOURCES.md section 4.
_OPTIONAL = {
    "agc2/AICU/GreenhouseClimate.csv": "4cc9f8d9a7f919b53f0d1812a1ebda972f326854",
    "agc2/Automatoes/GreenhouseClimate.csv": "c27de2377dbc29f75a80b580f459ba04a85a7485",
    "agc2/Digilog/GreenhouseClimate.csv": "7e2c51404fc4c62e6aef11ecadff92d71f8dc967",
    "agc2/IUACAAS/GreenhouseClimate.csv": "22485206425c10b7103bb43fee6271f304afaecd",
    "agc2/TheAutomators/GreenhouseClimate.csv": "e28baff144d267cde0ce1cfb36fec738d25d0090",
    "agc1/AiCU/vip.csv": "543776a681a17e85753a2b1db3f06f9f99c553e9",
}
_OPTIONAL_SRC = {
    "agc2": ("CEAOD/Data", "36dc4698878292897654a6ef76b7d475e95d4917",
             "GH_Tomato/AutonomousGreenhouseChallenge_edition2/"),
    "agc1": ("CEAOD/Data", "589e83769e653e69d1551f5aafbf5f1fac16819e",
             "GH_Cucumber/AutonomousGreenhouseChallenge2018/"),
}


@lru_cache(maxsize=1)
def raw_files() -> dict[str, RawFile]:
    """Every registered raw file, keyed by its dataset-relative path."""
    text = resources.files("glaudit.data").joinpath("registry.json").read_text()
    out: dict[str, RawFile] = {}
    for f in json.loads(text)["files"]:
        out[f["path"]] = RawFile(path=f["path"], dataset=f["dataset"], kind=f["kind"],
                                 sha256=f["sha256"], bytes=f["bytes"], blob=f["blob"])
    for path, blob_id in _OPTIONAL.items():
        ds = path.split("/", 1)[0]
        repo, commit, prefix = _OPTIONAL_SRC[ds]
        out[path] = RawFile(path=path, dataset=ds, kind="original", git_blob=blob_id,
                            blob={"repo": repo, "commit": commit,
                                  "path": prefix + path.split("/", 1)[1]},
                            optional=True)
    return out


def raw_file(path: str) -> RawFile:
    """Look up one registered file; unknown paths are a :class:`ConfigError`."""
    try:
        return raw_files()[path]
    except KeyError:
        raise ConfigError(f"{path!r} is not a registered AGC raw file") from None


def files_of(dataset: str, *, include_optional: bool = True) -> list[RawFile]:
    """Registered files of one dataset (``agc1`` ... ``agc4``)."""
    if dataset not in RECORDS:
        raise ConfigError(f"unknown dataset {dataset!r}; known: {sorted(RECORDS)}")
    return [f for f in raw_files().values()
            if f.dataset == dataset and (include_optional or not f.optional)]


def sha256_of(path: Path, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(chunk), b""):
            h.update(block)
    return h.hexdigest()


def git_blob_of(path: Path) -> str:
    """Git blob id (sha1 of ``blob <size>\\0`` + bytes), as ``git hash-object`` prints."""
    data = Path(path).read_bytes()
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def verify(path: Path, entry: RawFile) -> None:
    """Raise :class:`ChecksumError` naming the file unless its bytes are the registered ones."""
    path = Path(path)
    if entry.bytes is not None and path.stat().st_size != entry.bytes:
        raise ChecksumError(path, f"size {path.stat().st_size} bytes, registry expects "
                                  f"{entry.bytes} (truncated or altered {entry.path})")
    if entry.sha256 is not None:
        got = sha256_of(path)
        if got != entry.sha256:
            raise ChecksumError(path, f"sha256 {got} differs from the registry's "
                                      f"{entry.sha256} for {entry.path}")
    elif entry.git_blob is not None:
        got = git_blob_of(path)
        if got != entry.git_blob:
            raise ChecksumError(path, f"git blob {got} differs from the official "
                                      f"{entry.git_blob} for {entry.path}")
