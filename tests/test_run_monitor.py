"""Reading a recorded series: each change stamped at its detection or at its onset."""

from __future__ import annotations

import numpy as np
import pytest

from hds_pbd.contact.monitor_api import MonitorState, run_monitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.demonstrator import default_demonstrations_dir
from hds_pbd.interpreter import interpret
from hds_pbd.recording import load_recording


class Scripted:
    """A monitor whose sample votes for the formation ``str(int(forces[0]))``; a vote for
    another formation than the current one is accepted after ``confirm`` in a row."""

    name = "scripted"

    def __init__(self, confirm: int = 3) -> None:
        self.confirm = confirm

    def initial_state(self) -> MonitorState:
        return MonitorState(current="2")

    def step(self, state: MonitorState, t: float, pose, forces) -> MonitorState:
        vote = str(int(forces[0]))
        if vote == state.current:
            return MonitorState(state.current, since=state.since, last_t=t)
        count = state.count + 1 if vote == state.candidate else 1
        if count >= self.confirm:
            return MonitorState(vote, since=t, last_t=t)
        return MonitorState(state.current, vote, count, state.since, last_t=t)


def _read(votes: list[int], onset: bool, confirm: int = 3) -> list[str]:
    n = len(votes)
    forces = np.zeros((n, 4))
    forces[:, 0] = votes
    return run_monitor(
        Scripted(confirm), 0.005 * np.arange(n), np.zeros((n, 4)), forces, onset=onset
    )


def test_a_change_is_stamped_at_the_first_of_its_confirming_samples() -> None:
    votes = [2, 2, 20, 20, 20, 20, 20]
    assert _read(votes, onset=False) == ["2", "2", "2", "2", "20", "20", "20"]
    assert _read(votes, onset=True) == ["2", "2", "20", "20", "20", "20", "20"]


def test_an_interrupted_run_is_not_part_of_the_onset() -> None:
    # 20 once, then back to 2: that vote never confirmed anything; the next run does.
    votes = [2, 20, 2, 20, 20, 20, 2, 2]
    assert _read(votes, onset=False) == ["2"] * 5 + ["20"] * 3
    assert _read(votes, onset=True) == ["2"] * 3 + ["20"] * 5
    # From sample 0, and a lone vote for 2 once in 20: that run confirms nothing.
    votes = [20, 20, 20, 2, 20, 20]
    assert _read(votes, onset=False) == ["2", "2", "20", "20", "20", "20"]
    assert _read(votes, onset=True) == ["20"] * 6


class Replay:
    """A monitor that ignores its samples and replays given states, one per sample."""

    name = "replay"

    def __init__(self, states: list[MonitorState]) -> None:
        self.states = states

    def initial_state(self) -> MonitorState:
        return MonitorState(current="2")

    def step(self, state: MonitorState, t: float, pose, forces) -> MonitorState:
        return self.states[round(t / 0.005)]


def test_an_onset_never_erases_the_visit_before_it() -> None:
    # 20's run began at sample 0; 33 became the candidate on the very sample 20 was
    # entered, and is confirmed at sample 3: it moves back to sample 2, not onto 1.
    states = [
        MonitorState("2", "20", 1),
        MonitorState("20", "33", 1),
        MonitorState("20", "33", 2),
        MonitorState("33"),
    ]
    times, zeros = 0.005 * np.arange(4), np.zeros((4, 4))
    assert run_monitor(Replay(states), times, zeros, zeros, onset=False) == ["2", "20", "20", "33"]
    assert run_monitor(Replay(states), times, zeros, zeros) == ["20", "20", "33", "33"]


@pytest.mark.parametrize("kind", ["learned", "geometric"])
def test_onset_and_detection_read_the_same_changes_on_a_demonstration(kind: str) -> None:
    rec = load_recording(default_demonstrations_dir() / "demo5.csv")
    monitor = make_monitor(kind, rec.header.get("noise"))
    online = run_monitor(monitor, rec.times, rec.poses, rec.forces, onset=False)
    stamped = run_monitor(monitor, rec.times, rec.poses, rec.forces)

    def changes(labels: list[str]) -> list[tuple[int, str]]:
        return [(k, labels[k]) for k in range(1, len(labels)) if labels[k] != labels[k - 1]]

    a, b = changes(online), changes(stamped)
    assert [s for _, s in a] == [s for _, s in b]  # the same formations in the same order
    shifts = [ka - kb for (ka, _), (kb, _) in zip(a, b)]
    assert min(shifts) >= 0 and max(shifts) > 0  # never later, some earlier
    # Between the changes every sample reads as on line.
    moved = {k for (ka, _), (kb, _) in zip(a, b) for k in range(kb, ka)}
    assert all(online[k] == stamped[k] for k in range(len(online)) if k not in moved)
    truth = np.array(rec.truth)
    assert np.mean(np.array(stamped) == truth) > np.mean(np.array(online) == truth)


def test_interpret_times_the_visits_at_their_onsets() -> None:
    rec = load_recording(default_demonstrations_dir() / "demo2.csv")
    monitor = make_monitor("learned", rec.header.get("noise"))
    stamped = run_monitor(monitor, rec.times, rec.poses, rec.forces)
    visits = interpret(rec, monitor)
    onsets = [k for k in range(1, len(stamped)) if stamped[k] != stamped[k - 1]]
    assert [v.time for v in visits[1:]] == [float(rec.times[k]) for k in onsets]
    assert [v.state for v in visits] == [stamped[0], *(stamped[k] for k in onsets)]


def test_learning_cuts_the_commands_on_line_and_times_the_paths_at_the_onsets() -> None:
    from hds_pbd.learning import learn_from_recordings

    path = default_demonstrations_dir() / "demo2.csv"
    rec = load_recording(path)
    learned = learn_from_recordings([path])
    monitor = make_monitor("learned", rec.header.get("noise"))
    online = run_monitor(monitor, rec.times, rec.poses, rec.forces, onset=False)
    assert learned.labels == [online]  # what the commands were cut on
    visits = interpret(rec, monitor)
    (demo,) = learned.demonstrations.demos
    assert demo.path == tuple(v.state for v in visits)
    # Each segment lasts from its visit's onset to the next one's.
    durations = [b.time - a.time for a, b in zip(visits, visits[1:])]
    assert [s.time for s in demo.segments] == pytest.approx(durations, abs=1e-3)
    detected = [float(rec.times[k]) for k in range(1, len(online)) if online[k] != online[k - 1]]
    onsets = [v.time for v in visits[1:]]
    assert len(onsets) == len(detected)
    assert all(o <= d for o, d in zip(onsets, detected)) and onsets != detected
