"""Cached context listings (`glaudit contexts`): same answer as the raw build, rebuilt when a
raw file, the code or the request changes."""
import pandas as pd
import pytest

from glaudit.data import contract, listing
from glaudit.data.registry import files_of
from glaudit.data.store import DataStore


def test_cached_listing_equals_the_build_and_skips_it(store, tmp_path, monkeypatch):
    built = listing.contexts(store, ["agc2"], cache=tmp_path)
    raw = contract.list_contexts(store, ["agc2"])
    assert list(built["id"]) == list(raw["id"]) and len(built) > 0
    assert list(built["start"]) == list(raw["start"].astype(str))

    def refuse(*a, **k):
        raise AssertionError("rebuilt although nothing changed")

    monkeypatch.setattr(contract, "list_contexts", refuse)
    again = listing.contexts(store, ["agc2"], cache=tmp_path)
    pd.testing.assert_frame_equal(again, built, check_dtype=False)
    assert again.attrs["omitted"] == built.attrs["omitted"]
    with pytest.raises(AssertionError, match="rebuilt"):
        listing.contexts(store, ["agc2"], cache=tmp_path, refresh=True)
    with pytest.raises(AssertionError, match="rebuilt"):  # another request: another entry
        listing.contexts(store, ["agc2"], contract.WindowSpec(max_windows=2), cache=tmp_path)


def test_key_follows_the_raw_files_and_the_request(tmp_path):
    entry = files_of("agc2")[0]
    path = tmp_path / entry.path
    path.parent.mkdir(parents=True)
    path.write_text("a")
    store = DataStore(tmp_path, "mirror")
    spec = contract.WindowSpec()
    k0 = listing._key(store, ["agc2"], spec, False)
    assert listing._key(store, ["agc2"], spec, False) == k0
    assert listing._key(store, ["agc2"], spec, True) != k0
    assert listing._key(store, ["agc2", "agc4"], spec, False) != k0
    path.write_text("ab")  # a changed raw file
    assert listing._key(store, ["agc2"], spec, False) != k0
    path.unlink()          # a removed one
    assert listing._key(store, ["agc2"], spec, False) not in (k0,)
