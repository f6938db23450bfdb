"""Seed 001's pattern on an experiment's summary: intervals by hand, verdicts, the report."""

import math

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hds_pbd.experiment.pattern import (
    FAILS,
    FAILS_WITHIN_NOISE,
    HOLDS,
    HOLDS_WITHIN_NOISE,
    NOT_TESTED,
    Difference,
    mean_difference,
    pattern_checks,
    rate_difference,
    verdict,
)
from hds_pbd.experiment.stats import summarise


def test_rate_difference_is_newcombes_hybrid_score_interval():
    # Newcombe (1998), Table II, example (a): 56/70 against 48/80, method 10.
    d = rate_difference(56, 70, 48, 80)
    assert d.value == pytest.approx(0.2)
    assert (d.low, d.high) == pytest.approx((0.0524, 0.3339), abs=1e-4)
    # At the ends it stays inside [-1, 1] and still spans 0 for 100/100 against 99/100.
    d = rate_difference(99, 100, 100, 100)
    assert d.value == pytest.approx(-0.01) and -1 < d.low < 0 < d.high < 1
    assert rate_difference(10, 10, 0, 10).low > 0.5
    with pytest.raises(ValueError, match="n = 0 and 5"):
        rate_difference(0, 0, 1, 5)


def test_mean_difference_by_hand():
    # 10 ± 2 over 4 against 7 ± 1 over 1... needs two values a side; 16 and 4 values here.
    d = mean_difference(10.0, 2.0, 16, 7.0, 1.0, 4)
    half = 1.959963984540054 * math.sqrt(4.0 / 16 + 1.0 / 4)
    assert (d.value, d.low, d.high) == pytest.approx((3.0, 3.0 - half, 3.0 + half))
    assert math.isnan(mean_difference(1.0, math.nan, 1, 2.0, 1.0, 5).low)
    assert str(Difference(-3.83, -5.03, -2.63)) == "-3.83 [-5.03, -2.63]"


def test_verdicts_by_where_the_interval_lies():
    assert verdict(Difference(-3.0, -4.0, -2.0), "lower") == HOLDS
    assert verdict(Difference(-1.0, -4.0, 2.0), "lower") == HOLDS_WITHIN_NOISE
    assert verdict(Difference(1.0, -2.0, 4.0), "lower") == FAILS_WITHIN_NOISE
    assert verdict(Difference(3.0, 2.0, 4.0), "lower") == FAILS
    assert verdict(Difference(3.0, 2.0, 4.0), "higher") == HOLDS
    assert verdict(Difference(0.0, -0.05, 0.05), "higher") == HOLDS_WITHIN_NOISE  # a tie
    assert verdict(Difference(-1.0, math.nan, math.nan), "higher") == FAILS_WITHIN_NOISE
    with pytest.raises(ValueError, match="'lower' or 'higher'"):
        verdict(Difference(0, 0, 0), "bigger")


@settings(max_examples=200, deadline=None)
@given(
    k_a=st.integers(0, 40), n_a=st.integers(1, 40), k_b=st.integers(0, 40), n_b=st.integers(1, 40)
)
def test_rate_difference_properties(k_a, n_a, k_b, n_b):
    k_a, k_b = min(k_a, n_a), min(k_b, n_b)
    d = rate_difference(k_a, n_a, k_b, n_b)
    assert -1.0 - 1e-12 <= d.low <= d.value <= d.high <= 1.0 + 1e-12
    # Swapping the two negates the difference and its interval.
    e = rate_difference(k_b, n_b, k_a, n_a)
    assert (e.value, e.low, e.high) == pytest.approx((-d.value, -d.high, -d.low))
    # A claim and its converse cannot both hold.
    assert not (verdict(d, "higher") == HOLDS and verdict(d, "lower") == HOLDS)


def _results(rows):
    """Trial rows from (name, path, success, execution_time, events, compute_time)."""
    return pd.DataFrame(
        [
            {
                "path_name": n,
                "path": p,
                "success": ok,
                "execution_time": t,
                "events": e,
                "compute_time": c,
                "infra_failure": False,
            }
            for n, p, ok, t, e, c in rows
        ]
    )


def _run(name, path, k, n, time, events, compute):
    """n trials, the first k successful, times and counts spread by ±1 about the given."""
    return [
        (name, path, i < k, time + (i % 3 - 1), events + (i % 2), compute + 0.1 * (i % 2))
        for i in range(n)
    ]


def test_pattern_checks_say_what_holds_and_what_is_within_the_noise():
    results = _results(
        _run("time", "2-5-1", 19, 20, 10.0, 5, 1.0)
        + _run("reliability", "2-21-9-1", 20, 20, 20.0, 9, 1.5)
        + _run("effort", "2-21-1", 10, 20, 12.0, 3, 0.8)
        + _run("even", "2-5-1", 19, 20, 10.0, 5, 1.0)  # time's path: not compared with time
        + _run("copy", "2-21-9-1", 5, 20, 30.0, 12, 2.0)
    )
    checks = {c.claim: c for c in pattern_checks(summarise(results))}
    fastest = checks["the time path is the fastest"]
    assert fastest.verdict == HOLDS and "against reliability's 19.9" in fastest.simulation
    assert "even" not in fastest.simulation  # the same path as time's
    assert fastest.paper == "34.3 s against 39.1-52.7 s"
    # 20/20 against 19/20 (time) and 10/20 (effort): the worst of the two is within the noise.
    most = checks["the reliability path seats most often"]
    assert most.verdict == HOLDS_WITHIN_NOISE
    assert "20/20 against time's 19/20" in most.simulation and "effort's 10/20" in most.simulation
    assert "even" not in most.simulation  # time's path, compared once
    assert checks["the effort path has the fewest events"].verdict == HOLDS
    assert checks["the effort path needs the least compute"].verdict == HOLDS
    assert checks["the time path is at least as fast as copying"].verdict == HOLDS
    assert checks["the reliability path seats at least as often as copying"].verdict == HOLDS
    assert checks["the effort path has at most as many events as copying"].verdict == HOLDS


def test_pattern_checks_that_fail_or_cannot_be_tested():
    # One planned path for every disposition, and copying faster than the time path.
    results = _results(
        _run("time", "2-5-1", 20, 20, 30.0, 5, 1.0)
        + _run("reliability", "2-5-1", 20, 20, 30.0, 5, 1.0)
        + _run("copy", "2-21-1", 20, 20, 10.0, 3, 0.5)
    )
    checks = {c.claim: c for c in pattern_checks(summarise(results))}
    assert checks["the time path is the fastest"].verdict == NOT_TESTED
    assert checks["the time path is the fastest"].simulation == "every planned path is 2-5-1"
    assert checks["the effort path has the fewest events"].verdict == NOT_TESTED
    assert checks["the time path is at least as fast as copying"].verdict == FAILS
    assert checks["the reliability path seats at least as often as copying"].verdict == (
        HOLDS_WITHIN_NOISE
    )
    # Copying that never seats has no execution time: any planned path is as fast.
    never = _results(
        _run("time", "2-5-1", 5, 5, 9.0, 4, 1.0) + _run("copy", "2-9-1", 0, 5, 9, 4, 1)
    )
    (check,) = [
        c for c in pattern_checks(summarise(never)) if c.claim.startswith("the time path is at")
    ]
    assert check.verdict == HOLDS and "copy has none" in check.simulation
