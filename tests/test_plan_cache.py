"""The planning map's cache (issue 22, class 1): a cache that cannot be written costs the
caching, never the finished build; a build stopped by Ctrl-C keeps its finished cells and
the next build runs only the rest (the build is a resumable sweep)."""

import warnings

import pytest

from bimodal.model.params import hopping_preset
from bimodal.planning import SurrogateGrid, load_or_build
from bimodal.planning import surrogate as sg

SMALL = SurrogateGrid(forces=(0.25, 1.0), torques=(0.003,), brake_times=(0.5,), phases=2)


def _counting(monkeypatch, stop_after=None):
    """Wrap the sweep the build runs: count the cells it computes (and, with
    ``stop_after``, press Ctrl-C once that many have finished)."""
    import bimodal.sweep as sw

    real, seen = getattr(sw.sweep, "real", sw.sweep), []

    def counted(*args, on_record=None, **kw):
        def record(rec):
            seen.append(rec["flat"])
            if stop_after is not None and len(seen) >= stop_after:
                raise KeyboardInterrupt
        return real(*args, on_record=record, **kw)

    counted.real = real
    monkeypatch.setattr(sw, "sweep", counted)
    return seen


@pytest.mark.slow
def test_a_build_stopped_by_ctrl_c_is_resumed_by_the_next(tmp_path, monkeypatch):
    from bimodal.sweep import SweepInterrupted

    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))
    seen = _counting(monkeypatch, stop_after=1)
    with pytest.raises(SweepInterrupted, match=r"planning map interrupted: [1-3] of 4 cells"
                                               r" finished and kept in") as err:
        load_or_build(hopping_preset(), SMALL, executor="serial", rebuild=True)
    assert err.value.checkpoint is not None and err.value.checkpoint.exists()
    seen = _counting(monkeypatch)
    s = load_or_build(hopping_preset(), SMALL, executor="serial", rebuild=True)
    # only the cells the first build did not finish (cells that differ only in F_Md share
    # their ramp and finish together)
    assert len(seen) == 4 - err.value.done
    assert s.source.endswith(".nc") and not err.value.checkpoint.exists()
    monkeypatch.undo()
    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path / "fresh"))
    fresh = load_or_build(hopping_preset(), SMALL, executor="serial")
    assert (fresh.d_mean == s.d_mean).all()   # the resumed map is the uninterrupted one


@pytest.mark.slow
def test_an_unwritable_cache_keeps_the_build(tmp_path, monkeypatch):
    from test_faults import tmpfs

    with tmpfs(tmp_path / "ro", read_only=True) as d:
        monkeypatch.setenv("BIMODAL_CACHE_DIR", str(d / "bimodal"))
        seen = _counting(monkeypatch)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            s = load_or_build(hopping_preset(), SMALL, executor="serial")
    assert s.source == "built, not cached" and len(seen) == 4   # 2 pairs x 2 phases
    msgs = [str(x.message) for x in w if "cannot be cached" in str(x.message)]
    assert len(msgs) == 1 and "building it without caching" in msgs[0], msgs


def test_the_cache_probe_says_why_it_cannot_write(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    assert sg._cache_writable(tmp_path / "new" / "bimodal") == ""     # created
    assert sg._cache_writable(f / "bimodal") != ""                    # under a file
