"""The closed loop on a built task other than the spindle: the peg in its hole, learned
from its own demonstrations, run by the same station and trial function."""

import pandas as pd
import pytest

from hds_pbd.cli import main
from hds_pbd.contact.formations import NO_CONTACT_ID, SEATED_ID
from hds_pbd.demonstration.waypoints import bundled_sketch_path
from hds_pbd.errors import InputError
from hds_pbd.execution import TrialSpec, learn_from_recordings, run_trial
from hds_pbd.task_model import bundled_task_model_path

PEG = str(bundled_task_model_path("peg_in_hole"))
STRAIGHT_IN = str(bundled_sketch_path("peg_in_hole", "straight-in"))


@pytest.fixture(scope="module")
def peg_run(tmp_path_factory):
    """The peg built with 5 seed poses a primitive, straight-in demonstrated with seeds 1
    and 2 (a few s of wall time each)."""
    d = tmp_path_factory.mktemp("peg")
    task = d / "task"
    assert main(["task", "build", PEG, "--out", str(task), "--seeds", "5"]) == 0
    recordings = []
    for seed in (1, 2):
        rec = d / f"straight-in-{seed}.csv"
        argv = ["demonstrate", "--task", str(task), "--waypoints", STRAIGHT_IN]
        assert main([*argv, "--seed", str(seed), "--out", str(rec), "--quiet"]) == 0
        recordings.append(str(rec))
    return d, task, tuple(recordings)


def test_a_task_directory_is_learned_from_its_own_recordings(peg_run):
    _, task, recordings = peg_run
    learned = learn_from_recordings(recordings, task=task)
    assert (NO_CONTACT_ID, SEATED_ID) in learned.commands
    into = learned.commands[(NO_CONTACT_ID, SEATED_ID)]
    assert into.demonstrated and into.segments >= 2
    # Straight in: along the hole's axis (+y), at the robot's half of the person's speed.
    vx, vy = into.command.velocity[:2]
    assert vy > 0 and abs(vx) < 0.3 * vy
    assert learned.gaps == {}  # the support localiser is the spindle's
    assert all(s in learned.task.states for path in learned.labels for s in path)


def test_a_task_directory_needs_its_recordings(peg_run):
    _, task, _ = peg_run
    with pytest.raises(InputError, match="demonstrations must be given") as e:
        learn_from_recordings(None, task=task)
    assert e.value.field == "recordings"


def test_a_trial_on_the_peg_seats_it_and_logs_its_load_cell(peg_run):
    d, task, recordings = peg_run
    logs = d / "logs"
    row = run_trial(
        TrialSpec(path_name="time", recordings=recordings, task=str(task), log_dir=str(logs))
    )
    assert row["success"], row["reason"]
    assert row["path"] == f"{NO_CONTACT_ID}-{SEATED_ID}"
    assert row["truth_path"].endswith(SEATED_ID)
    assert 0.5 < row["monitor_agreement"] <= 1.0
    timeline = pd.read_csv(logs / "timeline.csv", dtype={"formation": str, "truth": str})
    assert list(timeline.columns[-2:]) == ["f_block_x", "f_block_y"]
    assert timeline["f_block_y"].iloc[-1] > 0.5  # held pressed on the hole's bottom
    events = pd.read_csv(logs / "events.csv", dtype={"from": str, "to": str})
    assert list(events.columns[-2:]) == ["f_block_x", "f_block_y"]
    assert events["to"].iloc[-1] == SEATED_ID
