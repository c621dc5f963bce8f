"""Cost of glaudit's verified, strict reading against a plain ``pandas.read_csv``.

Reads AGC2 Reference ``GreenhouseClimate.csv`` (47,809 rows x 50 columns) both ways in one run
and prints the ratio. Needs a mirror: ``GLAUDIT_AGC_MIRROR=../shared/data/agc``.

    python benchmarks/read_throughput.py
"""
from __future__ import annotations

import time

import pandas as pd

from glaudit.data import readers
from glaudit.data.store import open_store

REL = "agc2/Reference/GreenhouseClimate.csv"


def best_of(fn, n=3) -> float:
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    store = open_store()
    path = store.root / REL
    plain = best_of(lambda: pd.read_csv(path, skipinitialspace=True))

    def strict():
        readers._agc2_climate.cache_clear()
        s = open_store()  # fresh store: sha256 verification included
        readers.agc2_climate(s, "Reference")
    ours = best_of(strict)
    print(f"plain pandas.read_csv: {plain:.3f} s")
    print(f"glaudit verified + strict reader: {ours:.3f} s")
    print(f"strict reader overhead ratio: {ours / plain:.2f}")


if __name__ == "__main__":
    main()
