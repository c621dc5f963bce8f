"""Command line: ``glaudit fetch | data check | contexts | export-context | score | reproduce |
effects | facilities | twin | diagnose``.

Exit codes: 0 success; 2 bad input or usage (a message naming the file, column or value, no
traceback; nothing is written); 1 a failure of ours, or of the solver on input that passed
validation (one line; ``-v`` for the detail); 130 interrupted (Ctrl-C) and 143 terminated
(SIGTERM), each with one line and nothing partial left behind.

Outputs never destroy inputs: ``--force`` replaces only a folder that a glaudit command made,
never the AGC mirror, the caches, the repository, an input or a folder that holds one; a
second command writing the same output while the first runs is refused (exit 2)."""
from __future__ import annotations

import argparse
import json
import logging
import os
import shlex
import signal
import sys
import threading

from glaudit.errors import GlauditError
from glaudit.gap.settings import SELECT_ON, Settings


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


def cmd_validate(a) -> int:
    from glaudit.data.contract import context_summary, read_context_dir

    ctx = read_context_dir(a.directory)
    s = context_summary(ctx)
    print(f"{a.directory}: valid contract directory ({s['crop']}; {s['hourly_rows']} hourly "
          f"rows, {s['valid_rows']} valid; {s['weather_rows']} weather rows; split at "
          f"{s['split_time']})")
    return 0


def _check_sources(sources: list[str] | None) -> None:
    """``--sources``: each a known source, none named twice."""
    from glaudit.data.contract import SOURCES
    from glaudit.errors import ConfigError

    unknown = [s for s in sources or [] if s not in SOURCES]
    if unknown:
        raise ConfigError(f"unknown source(s) {unknown}; known: {', '.join(SOURCES)}")
    twice = sorted({s for s in sources or [] if sources.count(s) > 1})
    if twice:
        raise ConfigError(f"--sources names {', '.join(twice)} more than once")


def cmd_contexts(a) -> int:
    from glaudit.data import listing
    from glaudit.data.contract import WindowSpec
    from glaudit.data.store import open_store
    from glaudit.errors import ConfigError

    _check_sources(a.sources)
    store = open_store(a.source)
    spec = WindowSpec() if a.all else WindowSpec(max_windows=a.max_windows)
    df = listing.contexts(store, a.sources, spec, every=a.all, refresh=a.refresh)
    for o in df.attrs.get("omitted", []):
        print(f"warning: team {o['source']}/{o['team']} left out: required raw file "
              f"{o['file']} is missing (run `glaudit data check`)", file=sys.stderr)
    if df.empty:
        raise ConfigError("no context qualifies in the selected sources")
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
    from glaudit.safeio import check_output_directory, output_directory

    check_output_directory(a.directory, force=a.force, protect=_source(a))
    ctx = load_context(open_store(a.source), a.id)
    with output_directory(a.directory, force=a.force, protect=_source(a)) as tmp:
        write_context_dir(ctx, tmp)
    print(f"wrote {a.id} to {a.directory}")
    return 0


def _is_scored_trace(path) -> bool:
    """Whether a file's header is that of a trace ``glaudit score`` wrote (an ``r_sum``
    column): the only kind of file ``score --force`` replaces."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            header = f.readline(65536)
    except OSError:
        return False
    return "r_sum" in [c.strip() for c in header.split(",")]


def cmd_score(a) -> int:
    from pathlib import Path

    from glaudit import components as C
    from glaudit.errors import ConfigError
    from glaudit.reproduce import atomic_write
    from glaudit.safeio import check_output_file

    src = Path(a.trace)
    target = Path(a.out) if a.out else src.with_name(src.stem + "_scored.csv")
    if target.exists() and src.exists() and target.resolve() == src.resolve():
        raise ConfigError(f"--out {target} is the input trace; choose another file")
    check_output_file(target, force=a.force, replaceable=_is_scored_trace)
    trace = C.read_trace(src)
    old = [c for c in trace.columns if c.startswith("r_")]
    if old:
        print(f"note: {src} already holds scores ({len(old)} r_* columns); they are replaced",
              file=sys.stderr)
        trace = trace.drop(columns=old)
    scores = C.score_frame(trace, a.crop)
    out = trace.join(scores.add_prefix("r_"))
    out["r_sum"] = scores.sum(axis=1)
    try:
        atomic_write(target, lambda t: out.to_csv(t, index=False))
    except OSError as exc:
        raise ConfigError(f"cannot write {target}: {exc.strerror or exc}") from None
    print(f"{len(out)} timesteps scored ({a.crop}) -> {target}")
    print("mean per timestep:")
    for k, v in scores.mean().items():
        print(f"  {k:22s} {v:+.5f}")
    return 0


def cmd_effects(a) -> int:
    from glaudit.gap.effects import EFFECTS

    records = [e.record() for e in EFFECTS.values()]
    if a.json:
        keys = ("name", "description", "units", "low", "high", "default", "kind", "source")
        print(json.dumps([{k: r[k] for k in keys} for r in records], indent=1))
        return 0
    print(f"{'effect':22} {'kind':6} {'default':>10} {'low':>10} {'high':>10}  units / description")
    for r in records:
        print(f"{r['name']:22} {r['kind']:6} {r['default']:>10.4g} {r['low']:>10.4g} "
              f"{r['high']:>10.4g}  {r['units']}: {r['description']}")
        if a.sources:
            print(f"{'':22} range: {r['source']}")
    return 0


def cmd_facilities(a) -> int:
    from glaudit.data import facilities
    from glaudit.data.store import open_store

    _check_sources(a.sources)
    table = facilities.facilities(open_store(a.source), a.sources)
    if a.json:
        print(json.dumps(_records(table), indent=1, allow_nan=False))
        return 0
    for (source, team), g in table.groupby(["source", "team"], sort=False):
        print(f"{source} / {team}")
        for r in g.itertuples():
            value = "-" if r.basis == "not documented" else _fmt(r.value)
            extra = f" ({r.spread}; {int(r.days)} days)" if r.spread else ""
            note = f"; {r.note}" if r.note else ""
            print(f"  {r.fact:30} {value} {r.unit if r.unit != '-' else ''}{extra}"
                  f"  [{r.basis}: {r.source_of_value}{note}]")
    return 0


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _records(table) -> list[dict]:
    from glaudit.runcache import jsonable

    return jsonable(table.to_dict("records"))


def _source(a) -> list:
    """The command's ``--source`` mirror as a protected place (none when not given)."""
    return [(a.source, f"the --source mirror {a.source}")] if getattr(a, "source", None) else []


def _load_one_context(a):
    from glaudit.data.contract import load_context
    from glaudit.data.store import open_store

    return load_context(open_store(a.source), a.context)


def cmd_claims(a) -> int:
    from pathlib import Path

    from glaudit import claims, paths
    from glaudit.errors import ConfigError

    tables = Path(a.tables) if a.tables else paths.TABLES
    if not tables.is_dir():
        raise ConfigError(f"--tables {tables}: no such folder")
    if not any(tables.glob("*.csv")):
        raise ConfigError(f"--tables {tables}: holds no tables (*.csv); run `glaudit reproduce` "
                          "or point at a folder of tables")
    read = {t for c in claims.REGISTRY.values() for t in c.tables}
    if not any((tables / f"{t}.csv").exists() for t in read):
        raise ConfigError(f"--tables {tables}: holds none of the {len(read)} tables the claims "
                          "read (e.g. tab_500k.csv); point at a folder of glaudit's tables")
    known = sorted({c.notebook for c in claims.REGISTRY.values()})
    if a.notebook is not None and a.notebook not in known:
        raise ConfigError(f"--notebook {a.notebook!r}: no claims registered for it; notebooks "
                          f"with claims: {', '.join(known)}")
    t = claims.evaluate(tables, a.notebook)
    if a.json:
        print(json.dumps(t.to_dict("records"), indent=1))
        return 0
    for r in t.itertuples():
        print(f"{r.verdict:16} {r.id:45} ours {r.ours} | preprint {r.preprint}\n"
              f"{'':16} {r.reason}")
    counts = t["verdict"].value_counts()
    print(f"{len(t)} claims: " + ", ".join(f"{n} {v}" for v, n in counts.items()))
    return 0


def cmd_report(a) -> int:
    from glaudit import site

    out = site.site_for(a.profile, a.out, force=a.force, update=a.update)
    print(f"report: {out / 'index.html'}")
    return 0


def cmd_twin(a) -> int:
    from glaudit.errors import ConfigError
    from glaudit.gap.effects import parse_assignment
    from glaudit.gap.twin import make_twin, write_twin
    from glaudit.safeio import check_output_directory, output_directory

    pairs = [parse_assignment(x) for x in a.effect or []]
    names = [n for n, _ in pairs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigError(f"--effect names {', '.join(twice)} more than once; give each effect "
                          "one magnitude")
    values = dict(pairs)
    check_output_directory(a.out, force=a.force, protect=_source(a))
    ctx = _load_one_context(a)
    twin, truth = make_twin(ctx, values, noise=a.noise, seed=a.seed)
    with output_directory(a.out, force=a.force, protect=_source(a)) as tmp:
        write_twin(twin, truth, tmp)
    what = ", ".join(f"{k}={v:g}" for k, v in values.items()) or "no effect (null twin)"
    print(f"wrote twin of {ctx.id} ({what}; noise {a.noise}, seed {a.seed}) to {a.out}")
    return 0


def cmd_diagnose(a) -> int:
    from glaudit.data.contract import read_context_dir
    from glaudit.data.grounding import with_inputs
    from glaudit.data.store import open_store
    from glaudit.gap import output
    from glaudit.gap.diagnose import diagnose
    from glaudit.gap.discover import with_discovery
    from glaudit.gap.effects import names
    from glaudit.safeio import check_output_directory, output_directory

    chosen = tuple(names(a.effects))
    check_output_directory(a.out, force=a.force, inputs=[a.data] if a.data else [],
                           protect=_source(a))
    if a.data:
        ctx, source, inputs = read_context_dir(a.data), a.data, [a.data]
        ctx = with_inputs(ctx, a.inputs)
    else:
        ctx, source, inputs = _load_one_context(a), None, []
        ctx = with_inputs(ctx, a.inputs, open_store(a.source) if a.inputs == "grounded"
                          else None)
    if a.scheduler:
        from glaudit.executor import SCHEDULER_ENV
        os.environ[SCHEDULER_ENV] = a.scheduler
    with output_directory(a.out, force=a.force, inputs=inputs, protect=_source(a)) as tmp:
        diag = diagnose(ctx, Settings(effects=chosen, seed=a.seed, n_jobs=a.n_jobs,
                                       select_on=a.select_on, energy_gate=a.energy_gate),
                        source=source)
        with_discovery(ctx, diag)
        output.write(diag, tmp)
    print_diagnosis(ctx.id, diag)
    print(f"wrote {a.out}/diagnosis.json")
    return 0


def print_diagnosis(name: str, diag) -> None:
    """The summary of a diagnosis that ``glaudit diagnose`` prints."""
    v, where, held = diag.verdict, diag.verdict.where, diag.heldout_J
    print(f"{name}: verdict {v.effect}; gap largest in {where['channel']} / "
          f"{where['regime']}; held-out J {held['before']:.3f} -> {held['after']:.3f} "
          f"(shrinkage {v.shrinkage:.1%})")
    inputs = diag.inputs
    print(f"  replay inputs: {inputs['mode']} (lamp power {inputs['lamp_power_W_m2']:.4g} W m-2, "
          f"{inputs['lamp_power_basis']}; grow pipe "
          f"{'prescribed' if inputs['grow_pipe_prescribed'] else 'not prescribed'}; rail-pipe "
          f"length {inputs['pipe_length_basis']})")
    base = inputs.get("baseline") or {}
    if base.get("heldout_J") is not None:
        print(f"  under gl-gym inputs the held-out J before any effect is {base['heldout_J']:.3f}")
    for r in diag.input_tracking:
        if "relative_error" in r:
            print(f"  energy closure {r['input']}: replayed {r['relative_error']:+.1%} of logged "
                  f"over {r['n']} days" + ("" if r["closure_ok"] else " (an input problem)"))
    for s in diag.selected:
        bound = f" (at its {s.at_bound} bound)" if s.at_bound else ""
        print(f"  selected {s.effect} = {s.magnitude:.4g} {s.units}{bound}")
    for b in v.beyond_bounds:
        said = "beyond the library" if b.get("replicated", True) else "at a bound on one half"
        print(f"  {said}: {b['pushes']}")
    noise, st = diag.noise, diag.settings
    judge = diag.judge or {}
    if judge.get("selected_on") == "scoring":
        print_judge(judge)
    if judge.get("selected_on") == "crossfit":
        print_crossfit(judge)
    elif not noise["gap_exceeds_noise"]:
        top = diag.candidates[0]
        said = (f"the selection-aware Monte Carlo test under the noise model: p = "
                f"{judge['p_selected']:.4f} for {judge['lead']}" if judge.get("p_selected")
                is not None else "the selection-aware Monte Carlo test under the noise model "
                "(run only when the held-out CI passes)")
        if judge.get("selected_on") != "scoring":
            said = (f"the family-wise max-T test over {len(st['effects'])} candidates under the "
                    f"noise model; the top one, {top.effect}, has p = "
                    + (f"{top.family_p:.4f}" if top.family_p is not None else "-"))
        print(f"  the held-out gap is within measurement noise (J {held['before']:.3f}"
              f" <= {st['none_factor']} x noise J {noise['J_noise']:.3f}): the first effect must "
              f"also pass {said} (supported only at or below {st['family_alpha']})")
    if v.aliases:
        print(f"  aliases of {diag.selected[0].effect}: {', '.join(v.aliases)} (fitted, each "
              f"reproduces all but {st['alias_ratio']:.0%} of its change; this window cannot "
              "tell them apart, so read the verdict as the group)")
    if v.ambiguous:
        print(f"  ambiguous: {' or '.join(v.ambiguous)} (the window cannot tell them apart; "
              "neither is supported)")
    print_energy_gate(diag.energy_gate)
    print_discovery(diag.discovered)


def print_energy_gate(g: dict | None) -> None:
    """The energy gate's lines (nothing when it was off)."""
    if g is None:
        return
    if not g.get("applied"):
        print(f"  energy gate: {g['note']}")
        return
    failing = ", ".join(g["failing"]) or "none"
    print(f"  energy gate: the default replay fails {failing}; "
          f"{len(g['closing'])} of {len(g['candidates'])} candidates close every logged input "
          f"at their fit ({', '.join(g['closing'][:4]) or 'none'}); may lead: "
          f"{', '.join(g['lead'][:4]) or 'none'}")
    if g["selection"]:
        fails = ", ".join(g["selection_fails"])
        print(f"    the selection ({' + '.join(g['selection'])}) "
              + (f"still fails {fails}: an input problem" if fails
                 else "puts in the logged energy"))


def print_judge(judge: dict) -> None:
    """The held-out judge's lines: what the scoring half proposed and what the held-out half
    says of each step."""
    if not judge.get("proposed"):
        print("  selected on the scoring half: nothing proposed")
        return
    print(f"  selected on the scoring half: {', '.join(judge['proposed'])}; the held-out half "
          f"{'confirms' if judge['confirmed'] else 'does not confirm'} the first "
          f"({judge['test']})")
    for r in judge.get("steps", []):
        print(f"    held-out shrinkage of {' + '.join(r['effects'])} over the step before: "
              f"{r['heldout_shrinkage']:.1%} (95 % CI {r['ci_low']:.1%} to {r['ci_high']:.1%})")


def print_crossfit(judge: dict) -> None:
    """The cross-fitted judge's lines: what each direction put forward, each effect's
    cross-fitted shrinkage over the whole window, and what is named."""
    put = judge["proposed_by"]
    print("  cross-fitted: selected on the scoring half, "
          f"{', '.join(put['scoring']) or 'nothing'}; selected on the held-out half, "
          f"{', '.join(put['heldout']) or 'nothing'}")
    for r in judge["tested"]:
        print(f"    {r['effect']}: cross-fitted shrinkage over the window "
              f"{r['crossfit_shrinkage']:.1%} ({r['level']:.1%} CI {r['ci_low']:.1%} to "
              f"{r['ci_high']:.1%}){'' if r['passes'] else ' (does not pass)'}")
    if judge.get("p_crossfit") is not None:
        print(f"    the window's gap is within noise: Monte Carlo p of the cross-fitted "
              f"selection {judge['p_crossfit']:.4f}")
    print(f"    {judge['named'] + ' named: ' if judge['named'] else 'nothing named: '}"
          f"{judge['note']}")


def print_discovery(found: dict | None) -> None:
    """The discovery stage's lines of the summary (nothing for a diagnosis without it)."""
    if not found:
        return
    if not found.get("ran"):
        print(f"  discovery beyond the library: {found['note']}")
        return
    if not found["found"]:
        print(f"  discovery beyond the library: {found['note']}")
        return
    judged = ("cross-fitted shrinkage against the selection refitted alone"
              if found.get("settings", {}).get("judge", "heldout") == "crossfit"
              else "held-out shrinkage on top of the selection")
    print(f"  discovered beyond the library ({judged} {found['heldout_shrinkage']:.1%}, CI "
          f"{found['ci_low']:.1%} to {found['ci_high']:.1%}; a hypothesis, not a library "
          f"effect):")
    for t in found["terms"]:
        halves = t.get("kept_on") or []
        kept = (f"; kept by the fit on the {' and the '.join(halves)} "
                f"{'halves' if len(halves) > 1 else 'half'}") if halves else ""
        share = (f"; out-of-fold contribution {t['contribution']:.1%}"
                 if t.get("contribution") is not None else "")
        print(f"    {t['balance']} source ~ {t['driver']} ({t['description']}): "
              f"{t['coefficient']:.3g} {t['units']} (95 % CI {t['ci_low']:.3g} to "
              f"{t['ci_high']:.3g}{kept}{share})")


def cmd_reproduce(a) -> int:
    from glaudit.reproduce import run
    from glaudit.executor import SCHEDULER_ENV

    if a.scheduler:
        os.environ[SCHEDULER_ENV] = a.scheduler  # the notebooks' sweeps inherit it
    if a.check:
        from glaudit.reproduce import check

        diffs = check(a.profile, a.only)
        for d in diffs:
            print(f"DIFFERS: {d}", file=sys.stderr)
        print(f"reproduce --check: {len(diffs)} committed table(s) differ")
        return 1 if diffs else 0
    run(a.profile, a.only)
    return 0


def _seed(text: str) -> int:
    """A seed: a whole number from 0 to 2**32 - 1 (what numpy's generators take)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 0 <= v < 2**32:
        raise argparse.ArgumentTypeError(f"{v} is outside 0 .. 2**32 - 1")
    return v


def _positive(text: str) -> int:
    """A whole number of at least 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v}: must be at least 1")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="glaudit", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true")
    sub = p.add_subparsers(dest="command", required=True)
    _data_commands(sub)
    _result_commands(sub)
    _gap_commands(sub)
    _user_commands(sub)
    return p


def _data_commands(sub) -> None:
    """fetch, data check | validate, contexts."""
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
    v = dsub.add_parser("validate", help="check a contract directory (your own logs): files, "
                        "columns, timestamps, plausible values and units, crop, split")
    v.add_argument("directory")
    v.set_defaults(func=cmd_validate)

    x = sub.add_parser("contexts", help="list replay contexts <dataset>/<team>/<window>/<policy>")
    _store_args(x)
    x.add_argument("--json", action="store_true", help="full records as JSON")
    x.add_argument("--sources", nargs="+", help="agc1 agc2 agc3-exp1 agc3-exp2 agc4")
    x.add_argument("--max-windows", type=_positive, default=1,
                   help="windows per team and policy")
    x.add_argument("--all", action="store_true", help="every qualifying candidate window "
                   "(daily stride, overlapping), not only the selected ones")
    x.add_argument("--refresh", action="store_true", help="rebuild the listing from the raw "
                   "files instead of the cache (it is rebuilt anyway when a file or the code "
                   "changes)")
    x.set_defaults(func=cmd_contexts)


def _result_commands(sub) -> None:
    """effects, facilities, claims, report."""
    ef = sub.add_parser("effects", help="the registry of named unmodelled effects")
    ef.add_argument("--json", action="store_true", help="list of {name, description, units, "
                    "low, high, default, kind, source}")
    ef.add_argument("--sources", action="store_true", help="say where each prior range "
                    "comes from")
    ef.set_defaults(func=cmd_effects)

    fa = sub.add_parser("facilities", help="the AGC compartments' facility facts (areas, "
                        "lamps, heating circuits, logged inputs), each with its source")
    _store_args(fa)
    fa.add_argument("--sources", nargs="+", help="agc1 agc2 agc3-exp1 agc3-exp2 agc4")
    fa.add_argument("--json", action="store_true", help="a JSON list of {source, team, fact, "
                    "value, unit, basis, spread, days, source_of_value, note}")
    fa.set_defaults(func=cmd_facilities)

    cl = sub.add_parser("claims", help="every preprint claim with our value and its verdict")
    cl.add_argument("--json", action="store_true", help="a JSON list of claim records")
    cl.add_argument("--tables", help="folder of the tables to judge (default: tables/)")
    cl.add_argument("--notebook", help="only the claims of one notebook, e.g. 08_agc_scoring")
    cl.set_defaults(func=cmd_claims)

    rp = sub.add_parser("report", help="a static HTML site of a profile's executed notebooks, "
                        "artifacts and claims")
    rp.add_argument("--profile", default="paper", choices=["paper", "smoke"])
    rp.add_argument("--out", help="target folder (default: docs/ for paper, "
                    "build/<profile>/report otherwise)")
    rp.add_argument("--force", action="store_true", help="replace a non-empty --out")
    rp.add_argument("--update", action="store_true", help="keep the existing site's pages of "
                    "notebooks not executed in build/<profile>/notebooks (artifacts and claims "
                    "are rebuilt)")
    rp.set_defaults(func=cmd_report)


def _gap_commands(sub) -> None:
    """twin, diagnose."""
    tw = sub.add_parser("twin", help="a synthetic log of a real context with known effects, "
                        "as a contract directory")
    _store_args(tw)
    tw.add_argument("--context", required=True, metavar="CONTEXT_ID")
    tw.add_argument("--effect", action="append", metavar="NAME=VALUE",
                    help="an effect at a magnitude in the units `glaudit effects` lists "
                    "(repeatable; none = a null twin)")
    tw.add_argument("--noise", choices=["default", "none"], default="default")
    tw.add_argument("--seed", type=_seed, default=0, help="noise seed (0 or more)")
    tw.add_argument("--out", required=True, metavar="DIR")
    tw.add_argument("--force", action="store_true", help="replace a non-empty --out")
    tw.set_defaults(func=cmd_twin)

    dg = sub.add_parser("diagnose", help="where the sim-to-real gap lies, which effect causes "
                        "it, how far it shrinks")
    _store_args(dg)
    which = dg.add_mutually_exclusive_group(required=True)
    which.add_argument("--context", metavar="CONTEXT_ID")
    which.add_argument("--data", metavar="DIR", help="a contract directory (your own logs, "
                       "or a twin)")
    dg.add_argument("--effects", default="all", metavar="all|NAME,...")
    dg.add_argument("--inputs", choices=["gl-gym", "grounded"], default="gl-gym",
                    help="the replay's inputs: gl-gym (the preprint's replay; twins are made "
                    "with it) or grounded (the lamp power, both heating circuits and the "
                    "heating energy the log measured; see glaudit.data.grounding)")
    dg.add_argument("--seed", type=_seed, default=0, help="bootstrap seed (0 or more)")
    dg.add_argument("--select-on", choices=list(SELECT_ON), default=Settings().select_on,
                    help="where candidates are ranked and selected: crossfit (default; each "
                    "half selects and the other judges, the effect named on the whole window "
                    "judged out of fold), scoring (the held-out half only judges) or heldout "
                    "(ranked, selected and judged on the held-out half, as before issue 34: "
                    "optimistic)")
    dg.add_argument("--energy-gate", action=argparse.BooleanOptionalAction,
                    default=Settings().energy_gate,
                    help="a candidate must put in the daily energy the log measured to be "
                    "selected, and the verdict's input problems are the selection's energy "
                    "closure (default on; acts only where the log measures daily energy; see "
                    "glaudit.gap.energy)")
    dg.add_argument("--n-jobs", type=_positive, default=None,
                    help="parallel workers (default: cores)")
    dg.add_argument("--scheduler", metavar="ADDRESS", help="fit candidates on a Dask cluster")
    dg.add_argument("--out", required=True, metavar="DIR")
    dg.add_argument("--force", action="store_true", help="replace a non-empty --out")
    dg.set_defaults(func=cmd_diagnose)


def _user_commands(sub) -> None:
    """export-context, score, reproduce."""
    e = sub.add_parser("export-context", help="write one context as a contract directory")
    _store_args(e)
    e.add_argument("id")
    e.add_argument("directory")
    e.add_argument("--force", action="store_true", help="replace a non-empty directory")
    e.set_defaults(func=cmd_export)

    s = sub.add_parser("score", help="score your own per-timestep trace (CSV) with the seven "
                       "components")
    s.add_argument("trace", help="CSV with t_air (°C), rh_air (%%), co2_air (ppm), radiation "
                   "(W m-2), t_out (°C) and controls boil, co2, thscr, vent, lamp, blscr in [0, 1]")
    s.add_argument("--crop", required=True, choices=["tomato", "cherry_tomato", "cucumber"])
    s.add_argument("--out", metavar="CSV", help="default: <trace>_scored.csv beside the input")
    s.add_argument("--force", action="store_true", help="replace an existing output file")
    s.set_defaults(func=cmd_score)

    r = sub.add_parser("reproduce", help="execute the notebooks with papermill")
    r.add_argument("--profile", required=True, choices=["smoke", "paper"])
    r.add_argument("--only", nargs="+", metavar="NOTEBOOK", help="notebook stems, e.g. 00_data")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the notebooks' training sweeps on a Dask cluster (tcp://host:port)")
    r.add_argument("--check", action="store_true", help="re-execute into a scratch folder and "
                   "fail, naming the table and first differing cell, where a committed table "
                   "differs")
    r.set_defaults(func=cmd_reproduce)


class Terminated(BaseException):
    """SIGTERM, raised where the program is, so that every output under construction is
    removed on the way out (like Ctrl-C)."""


def _terminate(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    try:
        a = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage error (or --help)
        return exc.code if isinstance(exc.code, int) else 2
    from glaudit import interrupt

    previous = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    in_main_thread = threading.current_thread() is threading.main_thread()
    if in_main_thread:
        interrupt.requested.clear()
        signal.signal(signal.SIGTERM, _terminate)
        signal.signal(signal.SIGINT, interrupt.handler)
    # what the run cache records as the command (inherited by the notebooks' kernels)
    before = os.environ.get("GLAUDIT_COMMAND")
    os.environ["GLAUDIT_COMMAND"] = shlex.join(["glaudit", *(sys.argv[1:] if argv is None
                                                              else argv)])
    try:
        return _main(a)
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
        if before is None:
            os.environ.pop("GLAUDIT_COMMAND", None)
        else:
            os.environ["GLAUDIT_COMMAND"] = before


def _main(a) -> int:
    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return a.func(a)
    except KeyboardInterrupt:
        print("glaudit: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("glaudit: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except BrokenPipeError:  # e.g. `glaudit claims | head`: the reader stopped, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except GlauditError as exc:
        from glaudit.gap.window import SolverError
        from glaudit.reproduce import ReproduceError

        if isinstance(exc, SolverError):  # one line; the solver's own messages go to -v
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            print(f"glaudit: error: {first}" + ("" if a.verbose else
                  " (rerun with -v for the solver's messages)"), file=sys.stderr)
            return 1
        print(f"glaudit: error: {exc}", file=sys.stderr)
        return 1 if isinstance(exc, ReproduceError) else 2
    except Exception as exc:  # a failure of ours: say so and where to look
        from glaudit import interrupt

        if interrupt.requested.is_set():  # Ctrl-C inside the solver, re-raised as another error
            print("glaudit: interrupted", file=sys.stderr)
            return 130
        if a.verbose:
            raise
        print(f"glaudit: internal error ({type(exc).__name__}: {exc}); rerun with -v for the "
              "traceback and report it", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
