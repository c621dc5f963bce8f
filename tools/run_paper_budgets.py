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

from glaudit import audit, paths, sim
from glaudit.profiles import get_profile
from glaudit.train import run_state, run_sweep


PRIORITY = ("02", "10", "10-1M", "07", "04", "04-S3")


def queue() -> list[tuple[str, object]]:
    prof = get_profile("paper")
    out = []
    p = prof.parameters("02_learnability")
    out += [("02", audit.base_spec(p, cfg, s)) for s in p["seeds"] for cfg in sim.CONFIGS]
    p = prof.parameters("07_actuation_sweep")
    out += [("07", audit.base_spec(p, "scalar_tomato", s)) for s in p["seeds"]]
    out += [("07", audit.with_weight(audit.base_spec(p, "component_tomato", s),
                                     "actuation_proxy", w))
            for w in p["proxy_weights"] for s in p["seeds"]]
    p = prof.parameters("04_ablation")
    groups = audit.ablation_specs(p, p["seeds"], p["pairs_of"])
    out += [("04-S3" if "+" in name else "04", s) for name, g in groups.items() for s in g]
    p = prof.parameters("10_calibrated_ppo")
    from glaudit import calibrate
    from glaudit.data.store import open_store

    _, res = calibrate.profile_search(open_store(), p["contexts"], p["n_candidates"],
                                      p["search_seed"], n_jobs=p["n_jobs"])
    cand = tuple(sorted(res.selected_values.items()))
    for phase, steps in (("10", p["total_steps"]), ("10-1M", p["total_steps_long"])):
        out += [(phase, audit.base_spec(p, cfg, s, total_steps=steps, params=cand))
                for s in p["seeds"] for cfg in ("scalar_tomato", "component_tomato")]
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
