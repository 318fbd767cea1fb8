"""``deckland bench-speed --updates``: each variant's median and fastest of at least five
timed updates after a warm-up, bf16 only where the CPU has AMX (and the learner falls
back to fp32 elsewhere)."""

import pytest

from deckland import hardware
from deckland.studies import speed

pytest.importorskip("torch")


@pytest.mark.parametrize("amx", [False, True])
def test_update_timings_report_a_median_and_a_minimum_and_bf16_only_with_amx(monkeypatch, amx):
    monkeypatch.setattr(hardware, "has_amx", lambda: amx)
    rows = speed.bench_updates(batch_sizes=(4,), threads=1, repeats=5, warmup=1)
    variants = [(r["layout"], r["variant"]) for r in rows]
    assert variants[:2] == [("qlab", "fp32"), ("qlab", "fp32 channels-last")]
    assert ("nature", "fp32") in variants
    assert (("qlab", "bf16 autocast channels-last") in variants) == amx
    for r in rows:
        assert 0 < r["ms_min"] <= r["ms_median"] and r["repeats"] == 5
    assert rows[0]["speedup"] == 1.0
    table = speed.format_updates(rows)
    assert "median and fastest of 5 after a warm-up" in table
    assert ("no AMX" in table) == (not amx)


def test_fewer_than_five_repeats_are_refused():
    with pytest.raises(ValueError, match="repeats must be >= 5"):
        speed.bench_updates(batch_sizes=(4,), repeats=3)


def test_the_learner_uses_bf16_only_where_the_cpu_has_amx(monkeypatch):
    from deckland.agents.dqn import DQNLearner

    monkeypatch.setattr(hardware, "has_amx", lambda: False)
    assert not DQNLearner(5, bf16=True).bf16
    monkeypatch.setattr(hardware, "has_amx", lambda: True)
    assert DQNLearner(5, bf16=True).bf16 and not DQNLearner(5, bf16=False).bf16
