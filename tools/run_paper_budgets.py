"""Train every paper-profile PPO run into the run cache, resumably, in priority order.

The queue is built from the same profile parameters and spec functions the notebooks use, so
``glaudit reproduce --profile paper`` afterwards finds every run cached. Phases:

* ``02`` learnability (also read by ``03``): 3 configs x 3 seeds x 500k steps;
* ``10`` calibrated simulator (candidate of the cached search): scalar and component x 3
  seeds x 500k, and ``10-1M``: the same to 1M steps, each continuing its finished 500k run;
* ``07`` actuation-proxy sweep: scalar + 6 proxy weights x 3 seeds x 100k;
* ``04`` ablation S1/S2: scalar, full and 7 one-outs x 3 seeds x 100k;
* ``04-S3`` ablation pairs: 21 pairs x 3 seeds x 100k.

They run as one sweep in the order of ``PRIORITY`` (the calibrated branch first: it is the
closest to complete); ``train.run_sweep`` starts each 1M run after its 500k run and lets it
wait for it, so both cores stay busy without a barrier between budgets. Runs shared between
phases (e.g. the 100k scalar baseline) are trained once. Stop it at any time; a restart
continues from each run's last 50k-step checkpoint.

    nohup nice .venv/bin/python tools/run_paper_budgets.py > build/paper_runs.log 2>&1 &
    .venv/bin/python tools/run_paper_budgets.py --list      # what is done, what is left
"""
import argparse
import json

from glaudit import experiments as X, paths
from glaudit.profiles import get_profile
from glaudit.train import run_state, run_sweep


PRIORITY = ("02", "10", "10-1M", "07", "04", "04-S3")


def queue() -> list[tuple[str, object]]:
    """Every paper-profile run as (phase, spec), from :mod:`glaudit.experiments` (the specs
    the notebooks build), deduplicated in the order listed."""
    prof = get_profile("paper")
    out = [("02", s) for s in X.all_runs("02_learnability", prof.parameters("02_learnability"))]
    out += [("07", s) for s in X.all_runs("07_actuation_sweep",
                                          prof.parameters("07_actuation_sweep"))]
    for name, group in X.ablation_runs(prof.parameters("04_ablation")).items():
        out += [("04-S3" if "+" in name else "04", s) for s in group]
    p = prof.parameters("10_calibrated_ppo")
    cand, _ = X.calibration_candidate(p)
    runs = X.calibrated_ppo_runs(p, cand)
    out += [("10", s) for s in runs["S8"]] + [("10-1M", s) for s in runs["S9"]]
    seen, unique = set(), []
    for phase, s in out:
        if s.key() not in seen:
            seen.add(s.key())
            unique.append((phase, s))
    return unique


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", nargs="*", default=list(PRIORITY), choices=PRIORITY)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--list", action="store_true", help="print each run's state and exit")
    a = ap.parse_args()
    cache = paths.run_cache_dir()
    todo = [(ph, s) for ph, s in queue() if ph in a.phases]
    for ph, s in todo:
        print(f"{ph:6s} {s.key()} {s.name:55s} {run_state(s, cache)}", flush=True)
    if a.list:
        return
    group = [s for p in PRIORITY for ph, s in todo if ph == p]
    for r in run_sweep(group, cache, n_jobs=a.n_jobs) if group else []:
        print(json.dumps({"name": r["name"], "native_return": r["native_return"]}), flush=True)


if __name__ == "__main__":
    main()
