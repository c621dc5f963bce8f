"""Train the 9 paper-profile learnability runs (3 configs x 3 seeds, 500k steps) into the run
cache, resumably; ``glaudit reproduce --profile paper --only 02_learnability`` then reads them.

    nohup .venv/bin/python tools/run_paper_learnability.py > build/paper_runs.log 2>&1 &
"""
from glaudit import audit, paths, sim
from glaudit.profiles import get_profile
from glaudit.train import run_sweep

p = get_profile("paper").parameters("02_learnability")
specs = [audit.base_spec(p, cfg, s) for s in p["seeds"] for cfg in sim.CONFIGS]
for s in specs:
    print(s.name, s.key(), flush=True)
for r in run_sweep(specs, paths.run_cache_dir(), n_jobs=p["n_jobs"]):
    print(r["name"], r["native_return"], flush=True)
