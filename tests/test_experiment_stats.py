"""Per-path statistics: Wilson intervals worked by hand, counts, means and spreads."""

import math

import numpy as np
import pandas as pd
import pytest

from hds_pbd.experiment.stats import SUMMARY_COLUMNS, summarise, wilson_interval

# By hand with z = 1.96 (z^2 = 3.8416), n = 10: denominator 1 + z^2/n = 1.38416;
# centre (p + 0.19208) / 1.38416; half-width 1.96 / 1.38416 * sqrt(p(1-p)/10 + 0.009604).
#   6/10: centre 0.79208 / 1.38416 = 0.572246, half 1.416021 * 0.183314 = 0.259577
#   10/10: low 1 / 1.38416 = 0.722460, high 1
#   0/10: high 0.38416 / 1.38416 = 0.277540
#   7/10: centre 0.89208 / 1.38416 = 0.644492, half 1.416021 * 0.174940 = 0.247719
HAND = [
    (6, 10, 0.572246 - 0.259577, 0.572246 + 0.259577),
    (10, 10, 0.722460, 1.0),
    (0, 10, 0.0, 0.277540),
    (7, 10, 0.644492 - 0.247719, 0.644492 + 0.247719),
]


@pytest.mark.parametrize("k,n,low,high", HAND)
def test_wilson_interval_by_hand(k, n, low, high):
    np.testing.assert_allclose(wilson_interval(k, n, z=1.96), (low, high), atol=2e-6)


def test_wilson_interval_at_95_percent_matches_the_tables():
    # The four-decimal 95 % intervals of 6/10 and 8/10 that statistics tables give.
    np.testing.assert_allclose(wilson_interval(6, 10), (0.3127, 0.8318), atol=1e-4)
    np.testing.assert_allclose(wilson_interval(8, 10), (0.4902, 0.9433), atol=1e-4)


def test_wilson_interval_of_no_trials_is_nan_and_bad_counts_are_refused():
    assert all(math.isnan(v) for v in wilson_interval(0, 0))
    with pytest.raises(ValueError, match="0 <= successes <= n"):
        wilson_interval(3, 2)


def _rows():
    return pd.DataFrame(
        {
            "path_name": ["time"] * 4 + ["even"] * 3,
            "trial": [0, 1, 2, 3, 0, 1, 2],
            "success": [True, True, False, False, True, False, False],
            "execution_time": [30.0, 34.0, 50.0, np.nan, 40.0, 45.0, 47.0],
            "events": [8, 8, 9, pd.NA, 5, 6, 7],
            "replans": [0, 0, 1, pd.NA, 0, 1, 2],
            "compute_time": [1.0, 1.2, 1.4, np.nan, 0.5, 0.7, 0.9],
            "wall_time": [5.0, 5.0, 5.0, np.nan, 4.0, 4.0, 4.0],
            "path": ["2-5-1"] * 3 + [""] + ["2-21-1"] * 3,
            "error": [False, False, True, False, False, False, False],
            "infra_failure": [False, False, False, True, False, False, False],
            # Two time trials went back to the start (one of them twice); the
            # infrastructure failure's restart is not counted; unreadable JSON is none.
            "extra": [
                '{"restarts": 1}',
                '{"restarts": 0, "monitor_agreement": 0.9}',
                '{"restarts": 2, "monitor_agreement": 0.8}',
                '{"restarts": 1, "monitor_agreement": 0.4}',
                "",
                "not json",
                '{"max_force": 3.0}',
            ],
        }
    )


def test_summary_counts_means_and_spreads():
    s = summarise(_rows()).set_index("path_name")
    assert list(s.reset_index().columns) == list(SUMMARY_COLUMNS)
    t = s.loc["time"]
    # The infrastructure failure is counted apart; the error is a failed trial.
    assert (t["n"], t["successes"], t["errors"], t["infra_failures"]) == (3, 2, 1, 1)
    assert t["success_rate"] == pytest.approx(2 / 3)
    assert t["path"] == "2-5-1"
    assert t["exec_time_mean"] == pytest.approx(32.0)  # successful trials only
    assert t["exec_time_std"] == pytest.approx(math.sqrt(8.0))  # (2^2 + 2^2) / (2 - 1)
    assert t["exec_time_all_mean"] == pytest.approx(38.0)
    assert t["events_mean"] == pytest.approx(25 / 3)
    assert t["compute_time_mean"] == pytest.approx(1.2)
    assert t["restarted"] == 2 and s.loc["even"]["restarted"] == 0
    # (0.9 + 0.8) / 2: the counted trials that have the figure (not the infrastructure
    # failure's 0.4); none of the even rows has it.
    assert t["monitor_agreement_mean"] == pytest.approx(0.85)
    assert math.isnan(s.loc["even"]["monitor_agreement_mean"])
    assert t["compute_time_std"] == pytest.approx(0.2)
    e = s.loc["even"]
    assert (e["n"], e["successes"]) == (3, 1)
    assert e["exec_time_mean"] == 40.0 and math.isnan(e["exec_time_std"])  # one value
    assert e["replans_mean"] == pytest.approx(1.0) and e["replans_std"] == pytest.approx(1.0)
    np.testing.assert_allclose((e["ci_low"], e["ci_high"]), wilson_interval(1, 3))


def test_summary_keeps_the_order_asked_for_and_paths_without_rows():
    s = summarise(_rows(), order=["even", "copy", "time"])
    assert list(s["path_name"]) == ["even", "copy", "time"]
    copy = s.set_index("path_name").loc["copy"]
    assert copy["n"] == 0 and math.isnan(copy["success_rate"]) and math.isnan(copy["ci_low"])


def test_wilson_interval_ends_are_exact():
    from hds_pbd.experiment.stats import wilson_interval

    for n in range(1, 60):
        assert wilson_interval(n, n)[1] == 1.0
        assert wilson_interval(0, n)[0] == 0.0


def test_events_per_planned_event_is_the_median_ratio():
    # Planned 2-62-20-1 (3 events): 3, 6 and 12 events realised -> ratios 1, 2, 4; median 2.
    # A trial with no events recorded is left out; a path of one state has no ratio.
    results = pd.DataFrame(
        {
            "path_name": ["time"] * 4 + ["home"],
            "path": ["2-62-20-1"] * 4 + ["1"],
            "success": [True, True, False, True, True],
            "events": [3, 6, 12, None, 0],
        }
    )
    summary = summarise(results).set_index("path_name")
    assert summary.loc["time", "events_per_planned"] == 2.0
    assert math.isnan(summary.loc["home", "events_per_planned"])
