"""The paper-budget run queue builds exactly the runs the notebooks will ask for."""
from collections import Counter
from dataclasses import replace
from conftest import load_script



def _tool():
    return load_script("tools/run_paper_budgets.py")


def test_paper_run_queue_is_deduplicated_and_ordered(monkeypatch):
    from types import SimpleNamespace

    from glaudit import calibrate
    from glaudit.data import store

    # the calibrated candidate comes from the cached search; a stand-in keeps this test fast
    monkeypatch.setattr(store, "open_store", lambda *a, **k: None)
    monkeypatch.setattr(calibrate, "profile_search", lambda *a, **k: (
        [], SimpleNamespace(selected_values={46: 20.0, 108: 5000.0})))
    tool = _tool()
    q = tool.queue()
    keys = [s.key() for _, s in q]
    assert len(keys) == len(set(keys))
    # 07's scalar baseline, weight-1.0 and weight-0.0 runs are 04's scalar, full and
    # no-actuation-proxy runs, so 04 adds 6 one-outs x 3 seeds
    assert Counter(ph for ph, _ in q) == {"02": 9, "07": 21, "04": 18, "04-S3": 63, "10": 6,
                                          "10-1M": 6}
    long = [s for ph, s in q if ph == "10-1M"]
    assert {replace(s, total_steps=500_000).key() for s in long} == \
        {s.key() for ph, s in q if ph == "10"}
    assert all(s.params == ((46, 20.0), (108, 5000.0)) for s in long)
    assert set(tool.PRIORITY) == {"02", "07", "04", "04-S3", "10", "10-1M"}
    # one sweep: every 1M run is placed after, and told to wait for, its 500k run (and a
    # 500k run of 02 after the 100k run of 04/07 with the same spec, which it continues)
    from glaudit import train

    order = train.continuation_order([s for p in tool.PRIORITY for ph, s in q if ph == p])
    pos = {s.key(): i for i, (s, _) in enumerate(order)}
    steps = {s.key(): s.total_steps for s, _ in order}
    for s, after in order:
        if s.total_steps == 1_000_000:
            assert after == replace(s, total_steps=500_000).key()
        if after is not None:
            assert pos[after] < pos[s.key()] and steps[after] < s.total_steps
    assert sum(a is not None for _, a in order) == 6 + 6  # 1M runs; 02's tomato runs at 100k
