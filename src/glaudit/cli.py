"""Command line: ``glaudit fetch | data check | contexts | export-context | score | reproduce``."""
from __future__ import annotations

import argparse
import json
import logging
import sys

from glaudit.errors import GlauditError


def _store_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--source", metavar="DIR", help="read-only local mirror laid out like the "
                   "AGC records (default: $GLAUDIT_AGC_MIRROR, else the download cache)")


def _print_check(statuses) -> int:
    from glaudit.data.store import summarize

    rows = summarize(statuses)
    print(f"{'dataset':8} {'crop':14} {'ok':>4} {'missing':>8} {'corrupt':>8} {'optional absent':>16}")
    for r in rows:
        print(f"{r['dataset']:8} {r['crop']:14} {r['ok']:>4} {r['missing']:>8} {r['corrupt']:>8} "
              f"{r['optional_absent']:>16}")
    bad = [s for s in statuses if s.status in ("missing", "corrupt")]
    for s in bad:
        print(f"{s.status.upper()}: {s.path} {s.detail}", file=sys.stderr)
    ok = sum(s.status == "ok" for s in statuses)
    print(f"{ok} files verified, {len(bad)} missing or corrupt")
    return 1 if bad else 0


def cmd_fetch(a) -> int:
    from glaudit.data.fetch import fetch

    store, statuses = fetch(a.source, datasets=a.dataset, cache=a.cache)
    print(f"data store: {store.root} ({store.origin})")
    return _print_check(statuses)


def cmd_check(a) -> int:
    from glaudit.data.store import open_store

    store = open_store(a.source, cache=a.cache)
    print(f"data store: {store.root} ({store.origin})")
    return _print_check(store.check(a.dataset))


def cmd_contexts(a) -> int:
    from glaudit.data.contract import WindowSpec, list_contexts
    from glaudit.data.store import open_store

    store = open_store(a.source)
    df = list_contexts(store, a.sources, WindowSpec(max_windows=a.max_windows))
    if a.json:
        rec = df.assign(start=df["start"].astype(str), end=df["end"].astype(str))
        print(json.dumps(rec.to_dict(orient="records"), indent=1))
    else:
        for cid in df["id"]:
            print(cid)
    return 0


def cmd_export(a) -> int:
    from glaudit.data.contract import load_context, write_context_dir
    from glaudit.data.store import open_store

    d = write_context_dir(load_context(open_store(a.source), a.id), a.directory)
    print(f"wrote {a.id} to {d}")
    return 0


def cmd_score(a) -> int:
    from pathlib import Path

    from glaudit import components as C
    from glaudit.reproduce import atomic_write

    trace = C.read_trace(a.trace)
    scores = C.score_frame(trace, a.crop)
    out = trace.join(scores.add_prefix("r_"))
    out["r_sum"] = scores.sum(axis=1)
    target = Path(a.out) if a.out else Path(a.trace).with_name(Path(a.trace).stem + "_scored.csv")
    atomic_write(target, lambda t: out.to_csv(t, index=False))
    print(f"{len(out)} timesteps scored ({a.crop}) -> {target}")
    print("mean per timestep:")
    for k, v in scores.mean().items():
        print(f"  {k:22s} {v:+.5f}")
    return 0


def cmd_reproduce(a) -> int:
    import os

    from glaudit.reproduce import run
    from glaudit.train import SCHEDULER_ENV

    if a.scheduler:
        os.environ[SCHEDULER_ENV] = a.scheduler  # the notebooks' sweeps inherit it
    run(a.profile, a.only)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="glaudit", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true")
    sub = p.add_subparsers(dest="command", required=True)

    f = sub.add_parser("fetch", help="obtain and verify the raw AGC files")
    _store_args(f)
    f.add_argument("--dataset", action="append", choices=["agc1", "agc2", "agc3", "agc4"])
    f.add_argument("--cache", metavar="DIR", help="download cache (default $GLAUDIT_CACHE)")
    f.set_defaults(func=cmd_fetch)

    d = sub.add_parser("data", help="data utilities")
    dsub = d.add_subparsers(dest="data_command", required=True)
    c = dsub.add_parser("check", help="verify every raw file against the registry's sha256")
    _store_args(c)
    c.add_argument("--dataset", action="append", choices=["agc1", "agc2", "agc3", "agc4"])
    c.add_argument("--cache", metavar="DIR")
    c.set_defaults(func=cmd_check)

    x = sub.add_parser("contexts", help="list replay contexts <dataset>/<team>/<window>/<policy>")
    _store_args(x)
    x.add_argument("--json", action="store_true", help="full records as JSON")
    x.add_argument("--sources", nargs="+", help="agc1 agc2 agc3-exp1 agc3-exp2 agc4")
    x.add_argument("--max-windows", type=int, default=1, help="windows per team and policy")
    x.set_defaults(func=cmd_contexts)

    e = sub.add_parser("export-context", help="write one context as a contract directory")
    _store_args(e)
    e.add_argument("id")
    e.add_argument("directory")
    e.set_defaults(func=cmd_export)

    s = sub.add_parser("score", help="score your own per-timestep trace (CSV) with the seven "
                       "components")
    s.add_argument("trace", help="CSV with t_air (°C), rh_air (%%), co2_air (ppm), radiation "
                   "(W m-2), t_out (°C) and controls boil, co2, thscr, vent, lamp, blscr in [0, 1]")
    s.add_argument("--crop", required=True, choices=["tomato", "cherry_tomato", "cucumber"])
    s.add_argument("--out", metavar="CSV", help="default: <trace>_scored.csv beside the input")
    s.set_defaults(func=cmd_score)

    r = sub.add_parser("reproduce", help="execute the notebooks with papermill")
    r.add_argument("--profile", required=True, choices=["smoke", "paper"])
    r.add_argument("--only", nargs="+", metavar="NOTEBOOK", help="notebook stems, e.g. 00_data")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the notebooks' training sweeps on a Dask cluster (tcp://host:port)")
    r.set_defaults(func=cmd_reproduce)
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return a.func(a)
    except GlauditError as exc:
        from glaudit.reproduce import ReproduceError

        print(f"glaudit: error: {exc}", file=sys.stderr)
        return 1 if isinstance(exc, ReproduceError) else 2


if __name__ == "__main__":
    raise SystemExit(main())
