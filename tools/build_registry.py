"""Build ``src/glaudit/data/registry.json`` from the mirror's MANIFEST.json and SOURCES.md.

Run once by a maintainer (``python tools/build_registry.py ../shared/data/agc``); the JSON it
writes is committed and is what the package trusts. For every raw file it records the expected
sha256 and size (from MANIFEST.json) and where the bytes can be obtained: the official archive
member for AGC2, and the public repository blob at a pinned commit for every file (the
provenance of the mirror, SOURCES.md section 8).
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

COMMITS = {
    "CEAOD/Data@589e83769e65": ("CEAOD/Data", "589e83769e653e69d1551f5aafbf5f1fac16819e"),
    "CEAOD/Data@36dc46988782": ("CEAOD/Data", "36dc4698878292897654a6ef76b7d475e95d4917"),
    "GauthierLeCompte/iot_greenhouse@a452033db2cc": (
        "GauthierLeCompte/iot_greenhouse", "a452033db2cc2d4b400d847289f9bea0f2369d22"),
    "xiaolongwang1215/causal-bridge-forecasting@afad9438a992": (
        "xiaolongwang1215/causal-bridge-forecasting", "afad9438a992f8183296eaf74251727f35e1fc3e"),
}
ROW = re.compile(r"^\| (?P<path>agc\d/[^|]+?) \| `(?P<sha>[0-9a-f]{64})` \| (?P<bytes>\d+) \|"
                 r"(?P<rest>.*)$")
SRC = re.compile(r"(?P<repo>[\w.-]+/[\w.-]+@[0-9a-f]{12}) `(?P<src>[^`]+)`")


def main(mirror: Path, out: Path) -> None:
    manifest = {m["path"]: m for m in json.loads((mirror / "MANIFEST.json").read_text())}
    sources: dict[str, dict] = {}
    for line in (mirror / "SOURCES.md").read_text().splitlines():
        m = ROW.match(line)
        if not m:
            continue
        s = SRC.search(m["rest"])
        if s and s["repo"] in COMMITS:
            repo, commit = COMMITS[s["repo"]]
            sources[m["path"].strip()] = {"repo": repo, "commit": commit, "path": s["src"]}
    files = []
    for path, entry in sorted(manifest.items()):
        files.append({
            "path": path,
            "sha256": entry["sha256"],
            "bytes": entry["bytes"],
            "dataset": entry["dataset"],
            "kind": entry["kind"],
            "blob": sources.get(path),
        })
    missing = [f["path"] for f in files if f["blob"] is None]
    out.write_text(json.dumps({"files": files}, indent=1) + "\n")
    print(f"wrote {len(files)} files to {out}; without a repository blob: {missing}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(__file__).resolve().parents[1] / "src/glaudit/data/registry.json")
