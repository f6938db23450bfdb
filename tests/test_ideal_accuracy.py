"""The accuracy bound of a detector that is right everywhere but while it waits."""

import numpy as np
import pytest

from hds_pbd.metrics import ideal_accuracy


def test_hand_computed_waits():
    t = np.arange(0.0, 1.0, 0.1)  # 10 samples, 0.0 .. 0.9
    # An event at 0.2 read 0.15 s late: the samples at 0.2 and 0.3 are wrong.
    assert ideal_accuracy(t, [0.2], [0.15]) == pytest.approx(0.8)
    # No wait: all right; never read: wrong up to the next event (0.2 .. 0.5) or the end.
    assert ideal_accuracy(t, [0.2], [0.0]) == 1.0
    assert ideal_accuracy(t, [0.2, 0.6], [None, 0.1]) == pytest.approx(1 - (4 + 1) / 10)
    assert ideal_accuracy(t, [0.2], [None]) == pytest.approx(0.2)
    # A wait longer than the gap to the next event ends at that event.
    assert ideal_accuracy(t, [0.2, 0.4], [1.0, 0.0]) == pytest.approx(0.8)


def test_coarser_sampling_counts_its_own_samples():
    fine = np.arange(0.0, 1.0, 0.001)
    coarse = fine[::5]
    # 30 ms of waiting in 1 s, counted at either rate.
    assert ideal_accuracy(fine, [0.5], [0.03]) == pytest.approx(0.97)
    assert ideal_accuracy(coarse, [0.5], [0.03]) == pytest.approx(0.97)


def test_no_events_is_all_right():
    assert ideal_accuracy([0.0, 1.0], [], []) == 1.0


@pytest.mark.parametrize(
    "args, message",
    [
        (([], [0.1], [0.0]), "at least one sample"),
        (([0.0], [0.1], []), "differ in number"),
        (([0.0], [0.1], [-1.0]), "delays\\[0\\]"),
        (([0.0], [0.1], [float("nan")]), "delays\\[0\\]"),
    ],
)
def test_refusals(args, message):
    with pytest.raises(ValueError, match=message):
        ideal_accuracy(*args)
