"""Scoring metrics: hand-computed cases and properties (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hds_pbd.metrics import (
    Event,
    accuracy,
    confusion_table,
    detection_delays,
    events,
    ideal_detection_delay,
    match_events,
    path_agrees,
    path_differences,
    spurious_events,
    state_path,
)

TRUTH = ["2", "2", "21", "21", "21", "27", "27", "8"]
SEEN = ["2", "2", "2", "21", "21", "21", "9", "8"]
TIMES = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]


def test_accuracy_by_hand():
    assert accuracy(TRUTH, SEEN) == 5 / 8
    assert accuracy(["a"], ["b"]) == 0.0
    assert accuracy(TRUTH, TRUTH) == 1.0


@pytest.mark.parametrize(
    ("truth", "seen", "message"),
    [([], [], "no samples"), (["a"], ["a", "b"], "differ in length: 1 and 2 samples")],
)
def test_accuracy_refuses(truth, seen, message):
    with pytest.raises(ValueError, match=message):
        accuracy(truth, seen)


def test_confusion_table_by_hand():
    table = confusion_table(TRUTH, SEEN)
    assert table.index.name == "truth" and table.columns.name == "recognised"
    assert list(table.index) == ["2", "21", "27", "8"]
    assert list(table.columns) == ["2", "21", "8", "9"]
    expected = [
        [2, 0, 0, 0],
        [1, 2, 0, 0],
        [0, 1, 0, 1],
        [0, 0, 1, 0],
    ]
    np.testing.assert_array_equal(table.to_numpy(), expected)
    assert table.to_numpy().sum() == len(TRUTH)
    assert table.loc["27", "9"] == 1 and table.loc["21", "2"] == 1


def test_confusion_table_with_given_labels():
    table = confusion_table(["a", "b"], ["b", "b"], labels=["c", "b", "a"])
    assert list(table.index) == ["c", "b", "a"] == list(table.columns)
    np.testing.assert_array_equal(table.to_numpy(), [[0, 0, 0], [0, 1, 0], [0, 1, 0]])
    with pytest.raises(ValueError, match=r"labels \['z'\] occur but are not in the given"):
        confusion_table(["a", "z"], ["a", "a"], labels=["a"])


def test_state_path_and_events_by_hand():
    assert state_path(TRUTH) == ["2", "21", "27", "8"]
    assert state_path(["a", "b", "b", "a"]) == ["a", "b", "a"]
    assert state_path([]) == []
    assert events(TIMES, TRUTH) == [(0.2, "2", "21"), (0.5, "21", "27"), (0.7, "27", "8")]
    assert events(TIMES, SEEN) == [(0.3, "2", "21"), (0.6, "21", "9"), (0.7, "9", "8")]
    assert events([0.0], ["a"]) == []
    assert isinstance(events(TIMES, TRUTH)[0], Event) and events(TIMES, TRUTH)[0].target == "21"
    with pytest.raises(ValueError, match="differ in length: 2 and 1"):
        events([0, 1], ["a"])


def test_match_events_by_hand():
    match = match_events(events(TIMES, TRUTH), events(TIMES, SEEN), window_s=0.5)
    # 2->21 at 0.2 is seen at 0.3; 21->27 is never seen; 27->8 at 0.7 is seen at 0.7.
    assert match.matches == (0, None, 2)
    assert match.delays_s[0] == pytest.approx(0.1) and match.delays_s[2] == 0.0
    assert match.delays_s[1] is None
    assert match.median_delay_s == pytest.approx(0.05)
    assert match.missed == (Event(0.5, "21", "27"),)
    assert match.spurious == (Event(0.6, "21", "9"),)
    delays, median = detection_delays(events(TIMES, TRUTH), events(TIMES, SEEN))
    assert delays == list(match.delays_s) and median == match.median_delay_s
    assert spurious_events(events(TIMES, TRUTH), events(TIMES, SEEN)) == [(0.6, "21", "9")]


def test_window_bounds_the_match():
    true = [(1.0, "a", "b")]
    assert match_events(true, [(1.5, "a", "b")], window_s=0.5).delays_s == (0.5,)
    late = match_events(true, [(1.6, "a", "b")], window_s=0.5)
    assert late.delays_s == (None,) and late.median_delay_s is None
    assert len(late.missed) == 1 and len(late.spurious) == 1
    early = match_events(true, [(0.9, "a", "b")])
    assert early.delays_s == (None,) and early.spurious == (Event(0.9, "a", "b"),)
    # the same target from another source still detects the event
    assert match_events(true, [(1.2, "c", "b")]).delays_s[0] == pytest.approx(0.2)
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="window_s must be finite and >= 0"):
            match_events(true, true, window_s=bad)


def test_chatter_is_spurious_and_one_detection_counts_once():
    true = [(1.0, "a", "b"), (1.1, "b", "a"), (1.2, "a", "b")]
    seen = [(1.25, "a", "b")]
    match = match_events(true, seen)
    assert match.matches == (0, None, None)
    assert match.delays_s[0] == pytest.approx(0.25)
    chatter = match_events([(1.0, "a", "b")], [(1.0, "a", "b"), (1.1, "b", "a"), (1.2, "a", "b")])
    assert chatter.delays_s == (0.0,)
    assert chatter.spurious == (Event(1.1, "b", "a"), Event(1.2, "a", "b"))


def test_no_events_at_all():
    match = match_events([], [])
    assert match.delays_s == () and match.median_delay_s is None
    assert match.missed == () and match.spurious == ()


labels = st.lists(st.sampled_from(["2", "21", "27", "8"]), min_size=1, max_size=60)


@settings(max_examples=60, deadline=None)
@given(labels)
def test_accuracy_of_a_sequence_with_itself_is_one(seq):
    assert accuracy(seq, seq) == 1.0
    table = confusion_table(seq, seq)
    assert np.array_equal(table.to_numpy(), np.diag(np.diag(table.to_numpy())))
    assert table.to_numpy().sum() == len(seq)


@settings(max_examples=60, deadline=None)
@given(labels, labels)
def test_accuracy_matches_the_confusion_diagonal(a, b):
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    table = confusion_table(a, b)
    diagonal = sum(table.loc[x, x] for x in table.index if x in table.columns)
    assert accuracy(a, b) == pytest.approx(diagonal / n)
    assert 0.0 <= accuracy(a, b) <= 1.0


@settings(max_examples=60, deadline=None)
@given(labels, labels, st.floats(0.0, 2.0))
def test_delays_are_never_negative_nor_beyond_the_window(a, b, window):
    n = min(len(a), len(b))
    times = np.arange(n) * 0.01
    match = match_events(events(times, a[:n]), events(times, b[:n]), window)
    for d in match.delays_s:
        assert d is None or 0.0 <= d <= window + 1e-9
    matched = sum(d is not None for d in match.delays_s)
    assert len(match.missed) + matched == len(match.true_events)
    assert len(match.spurious) + matched == len(match.recognised_events)


@settings(max_examples=60, deadline=None)
@given(labels, st.integers(0, 20), st.sampled_from([0.001, 0.01, 0.02]))
def test_shifting_by_k_samples_delays_every_event_by_k_dt(seq, k, dt):
    times = np.arange(len(seq)) * dt
    shifted = ([seq[0]] * k + seq)[: len(seq)]
    match = match_events(events(times, seq), events(times, shifted), window_s=0.5)
    kept = [e for e in events(times, seq) if e.t + k * dt <= times[-1] + 1e-12]
    assert [d for d in match.delays_s if d is not None] == pytest.approx([k * dt] * len(kept))
    assert len(match.missed) == len(match.true_events) - len(kept)
    assert match.spurious == ()
    if kept:
        assert match.median_delay_s == pytest.approx(k * dt)


def test_state_path_leaves_out_brief_visits():
    labels = list("AAAABBAAACCCCD")
    times = np.arange(len(labels)) * 0.01
    assert state_path(labels) == list("ABACD")
    # B lasts 20 ms: left out at 25 ms, and the two A visits become one.
    assert state_path(labels, times, min_visit_s=0.025) == list("ACD")
    # At 35 ms the second A (30 ms) goes too; at 45 ms every visit but the last (D, kept
    # however short).
    assert state_path(labels, times, min_visit_s=0.035) == list("ACD")
    assert state_path(labels, times, min_visit_s=0.045) == list("D")
    assert state_path(labels, times, min_visit_s=0.0) == list("ABACD")
    with pytest.raises(ValueError, match="min_visit_s must be finite"):
        state_path(labels, times, min_visit_s=-1.0)
    with pytest.raises(ValueError, match="needs the sample times"):
        state_path(labels, None, min_visit_s=0.01)


def test_path_agrees_by_hand():
    # A 40 ms, B 20 ms (brief at 25 ms), A 30 ms, C 40 ms, D the last.
    labels = list("AAAABBAAACCCCD")
    times = np.arange(len(labels)) * 0.01
    # Strict: only the truth's own path.
    assert path_agrees(labels, times, list("ABACD"), brief_s=0.0)
    assert not path_agrees(labels, times, list("ACD"), brief_s=0.0)
    # B is optional at 25 ms: shown, or left out with the A either side merged.
    assert path_agrees(labels, times, list("ABACD"))
    assert path_agrees(labels, times, list("ACD"))
    assert path_agrees(labels, times, list("AACD"))  # its repeats merged: A C D
    # The long visits may not be left out, nor anything added, nor the order changed.
    assert not path_agrees(labels, times, list("ABAD"))
    assert not path_agrees(labels, times, list("ABACED"))
    assert not path_agrees(labels, times, list("ACBD"))
    assert not path_agrees(labels, times, list("ABAC"))
    # At 35 ms the second A (30 ms) is optional too, but leaving it out while showing B
    # gives A B C D; leaving out both gives A C D.
    assert path_agrees(labels, times, list("ABCD"), brief_s=0.035)
    assert path_agrees(labels, times, list("ACD"), brief_s=0.035)
    # The last visit is never optional, however short.
    assert not path_agrees(labels, times, list("ABAC"), brief_s=1.0)
    assert path_agrees(labels, times, list("D"), brief_s=1.0)
    assert path_agrees([], [], [])
    assert not path_agrees([], [], ["A"])
    with pytest.raises(ValueError, match="brief_s must be finite"):
        path_agrees(labels, times, list("ACD"), brief_s=float("nan"))
    with pytest.raises(ValueError, match="13 times for 14"):
        path_agrees(labels, times[:-1], list("ACD"))


@settings(max_examples=200, deadline=None)
@given(
    labels=st.lists(st.sampled_from("ABC"), min_size=1, max_size=30),
    brief=st.sampled_from([0.0, 0.015, 0.025, 0.05]),
)
def test_path_agrees_properties(labels, brief):
    times = np.arange(len(labels)) * 0.005
    # The truth's own path always agrees, and so does the path with every brief visit left
    # out (state_path's min_visit_s), which is also the shortest that can agree.
    assert path_agrees(labels, times, state_path(labels), brief_s=brief)
    short = state_path(labels, times, min_visit_s=brief) if brief else state_path(labels)
    assert path_agrees(labels, times, short, brief_s=brief)
    # Strict agreement is equality.
    other = state_path(labels + ["C", "A"])
    assert path_agrees(labels, times, other, brief_s=0.0) == (other == state_path(labels))
    # Agreement only gets easier as brief_s grows.
    for path in (short, other, state_path(labels[::-1])):
        if path_agrees(labels, times, path, brief_s=brief):
            assert path_agrees(labels, times, path, brief_s=2 * brief + 0.01)


def test_path_differences_by_hand():
    # A 40 ms, B 20 ms, A 30 ms, C 40 ms, D the last (its own 0 ms: one sample).
    labels = list("AAAABBAAACCCCD")
    times = np.arange(len(labels)) * 0.01
    assert path_differences(labels, times, list("ABACD")) == ([], [])
    missed, extra = path_differences(labels, times, list("ACD"))
    assert [m[0] for m in missed] == ["B", "A"] and extra == []
    assert [m[1] for m in missed] == pytest.approx([0.02, 0.03])
    missed, extra = path_differences(labels, times, list("AXBACCD"))  # repeats merged
    assert missed == [] and extra == ["X"]
    missed, extra = path_differences(labels, times, list("ABAE"))  # C and D read as E
    assert [m[0] for m in missed] == ["C", "D"] and extra == ["E"]
    assert missed[1][1] == 0.0
    assert path_differences([], [], []) == ([], [])
    with pytest.raises(ValueError, match="13 times for 14"):
        path_differences(labels, times[:-1], list("ACD"))


@settings(max_examples=200, deadline=None)
@given(
    labels=st.lists(st.sampled_from("ABC"), min_size=1, max_size=30),
    path=st.lists(st.sampled_from("ABCD"), max_size=12),
)
def test_path_differences_properties(labels, path):
    times = np.arange(len(labels)) * 0.005
    missed, extra = path_differences(labels, times, path)
    # Nothing differs exactly when the paths are equal; the aligned parts add up.
    assert (not missed and not extra) == (state_path(path) == state_path(labels))
    common = len(state_path(labels)) - len(missed)
    assert common == len(state_path(path)) - len(extra) >= 0
    # Durations are the visits' own: none negative, together at most the recording's.
    assert all(d >= 0 for _, d in missed) and sum(d for _, d in missed) <= times[-1] + 1e-12
    # A path made of the truth's visits, some left out, misses those and adds nothing.
    kept = state_path(labels)[::2]
    if state_path(kept) == kept:
        assert path_differences(labels, times, kept).extra == []


# --- ideal_detection_delay -----------------------------------------------------------------


def test_ideal_delay_of_a_step_is_hand_computed():
    # |step| = 0.5 N, sigma 0.2 N, z = 4: (k + 1) 0.25 >= 0.64 first at k + 1 = 3 samples.
    assert ideal_detection_delay([0.5] * 10, 0.2, 4.0, 1e-3) == pytest.approx(3e-3)
    # The same step split over two components (0.3, 0.4) carries the same energy.
    assert ideal_detection_delay([[0.3, 0.4]] * 10, 0.2, 4.0, 1e-3) == pytest.approx(3e-3)


def test_ideal_delay_of_a_ramp_is_hand_computed():
    # 0.02 N per ms: sum_{i<=n} (0.02 i)^2 >= 0.64 <=> sum i^2 >= 1600; 1496 at n = 16, 1785
    # at n = 17.
    ramp = 0.02 * np.arange(1, 40)
    assert ideal_detection_delay(ramp, 0.2, 4.0, 1e-3) == pytest.approx(17e-3)


def test_ideal_delay_is_none_when_the_change_never_shows():
    assert ideal_detection_delay(np.zeros((50, 2)), 0.2, 3.0, 1e-3) is None
    assert ideal_detection_delay([0.01] * 5, 0.2, 3.0, 1e-3) is None


@pytest.mark.parametrize(
    "kwargs",
    [{"sigma": 0.0}, {"sigma": -1.0}, {"z": 0.0}, {"dt": float("nan")}, {"z": float("inf")}],
)
def test_ideal_delay_refuses_bad_parameters(kwargs):
    args = {"sigma": 0.2, "z": 3.0, "dt": 1e-3} | kwargs
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        ideal_detection_delay([1.0, 1.0], **args)


def test_ideal_delay_refuses_a_non_finite_or_badly_shaped_change():
    with pytest.raises(ValueError, match="finite"):
        ideal_detection_delay([1.0, float("nan")], 0.2, 3.0, 1e-3)
    with pytest.raises(ValueError, match="shape"):
        ideal_detection_delay(np.ones((2, 2, 2)), 0.2, 3.0, 1e-3)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-5, 5, allow_nan=False), min_size=1, max_size=40),
    st.floats(0.01, 2.0),
    st.floats(0.5, 6.0),
    st.floats(0.1, 10.0),
)
def test_ideal_delay_properties(change, sigma, z, scale):
    delay = ideal_detection_delay(change, sigma, z, 1e-3)
    # The ratio is scale-free: the change and the noise scaled together give the same delay.
    scaled = ideal_detection_delay([scale * c for c in change], scale * sigma, z, 1e-3)
    if delay is None:
        assert scaled is None or scaled == pytest.approx(len(change) * 1e-3)
    else:
        assert scaled is None or abs(scaled - delay) <= 1e-3 + 1e-12
    # More noise (or a higher threshold) never makes the change show sooner.
    noisier = ideal_detection_delay(change, 2 * sigma, z, 1e-3)
    if delay is None:
        assert noisier is None
    elif noisier is not None:
        assert noisier >= delay
