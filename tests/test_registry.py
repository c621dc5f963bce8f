import json
import subprocess

import pytest

from glaudit.data import registry
from glaudit.errors import ChecksumError, ConfigError


def test_registry_matches_mirror_manifest(mirror):
    manifest = {m["path"]: m for m in json.loads((mirror / "MANIFEST.json").read_text())}
    files = {p: f for p, f in registry.raw_files().items() if not f.optional}
    assert set(files) == set(manifest)
    for p, f in files.items():
        assert f.sha256 == manifest[p]["sha256"] and f.bytes == manifest[p]["bytes"]


def test_every_required_file_has_a_download_location():
    for f in registry.raw_files().values():
        assert f.url or f.archive_member, f.path
    agc2 = registry.RECORDS["agc2"]
    assert agc2.archive == "AutonomousGreenhouseChallenge_edition2.7z"
    assert agc2.archive_md5 == "2a0c7f3332881caef54ca8f4dc60c9a3"
    assert registry.raw_file("agc2/Reference/GreenhouseClimate.csv").archive_member == \
        "Reference/GreenhouseClimate.csv"


def test_optional_official_files_are_registered_by_git_blob():
    opt = {p for p, f in registry.raw_files().items() if f.optional}
    assert {"agc2/AICU/GreenhouseClimate.csv", "agc1/AiCU/vip.csv"} <= opt
    assert registry.raw_file("agc2/Digilog/GreenhouseClimate.csv").git_blob.startswith("7e2c5140")


def test_git_blob_matches_git_hash_object(tmp_path):
    f = tmp_path / "x.csv"
    f.write_bytes(b"a,b\r\n1,2\r\n")
    out = subprocess.run(["git", "hash-object", str(f)], capture_output=True, text=True)
    assert registry.git_blob_of(f) == out.stdout.strip()


def test_verify_rejects_wrong_size_and_wrong_bytes(tmp_path):
    f = tmp_path / "x.csv"
    f.write_bytes(b"abc")
    good = registry.RawFile("agc9/x.csv", "agc9", "original", sha256=registry.sha256_of(f), bytes=3)
    registry.verify(f, good)
    with pytest.raises(ChecksumError, match="size 3 bytes.*expects 4"):
        registry.verify(f, registry.RawFile("agc9/x.csv", "agc9", "original", sha256=good.sha256,
                                            bytes=4))
    f.write_bytes(b"abd")
    with pytest.raises(ChecksumError, match=r"x\.csv.*sha256"):
        registry.verify(f, good)
    with pytest.raises(ChecksumError, match="git blob"):
        registry.verify(f, registry.RawFile("agc9/x.csv", "agc9", "original", git_blob="0" * 40))


def test_unknown_names_are_clear_errors():
    with pytest.raises(ConfigError, match="not a registered"):
        registry.raw_file("agc2/Nobody/GreenhouseClimate.csv")
    with pytest.raises(ConfigError, match="unknown dataset"):
        registry.files_of("agc9")
