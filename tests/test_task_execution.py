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
    # The gaps the demonstrations showed at the loaded contacts (for a support localiser):
    # the seated peg's tip on the bottom, within a millimetre.
    bottom = {k: v for k, v in learned.gaps.items() if k[0] == SEATED_ID}
    assert bottom and all(abs(v) < 1e-3 for v in bottom.values())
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


def test_a_push_on_the_bottom_is_read_as_the_bottom_not_a_wedge(peg_run):
    # A sample of a seated peg whose block sits off the sensor frame (a perturbation): the
    # sensed tip is 1.6 mm short of the bottom, the load cell reads 12 N along the hole.
    # Both walls are within the play, so a wedge across them explains the push too, by
    # squeezing; the peg's model makes that cost (monitor.squeeze), and the goal wins.
    import dataclasses as dc

    from hds_pbd.contact.monitors import GeometricMonitor
    from hds_pbd.contact.noise import NoiseModel
    from hds_pbd.contact.task_contact import load_task_contact

    _, task, _ = peg_run
    contact = load_task_contact(task)
    noise = NoiseModel(pose_std=(0.0005, 0.0005, 0.008727, 0.0002), force_std=0.2)
    pose, force = [0.0003, 0.0084, 1.5832, 0.0], [0.09, 12.17]
    tuned = GeometricMonitor(contact.catalogue, noise, geometry=contact.geometry)
    assert tuned.config.squeeze == contact.geometry.task.monitor.squeeze > 0
    plain = GeometricMonitor(
        contact.catalogue, noise, dc.replace(tuned.config, squeeze=0.0), contact.geometry
    )
    walls = {"wall_left", "wall_right", "lip_left", "lip_right"}

    def wedged(fid):
        labels = contact.catalogue.by_id(fid).primitives
        return sum(any(w in label for w in walls) for label in labels) >= 2

    assert wedged(plain.best(pose, force))
    assert tuned.best(pose, force) == SEATED_ID
    # A push off the hole's axis is no wedge's to explain: both read the same.
    assert tuned.scores(pose, [0.0, 0.0]) == plain.scores(pose, [0.0, 0.0])


def test_into_the_goal_from_a_contact_a_rigid_part_complies_across_the_hole(peg_run):
    from hds_pbd.contact.task_contact import load_task_contact
    from hds_pbd.control.dec_policy import INTO_GOAL_MIN_SPEED, DecParams, DecPolicy, DecState

    _, task, recordings = peg_run
    contact = load_task_contact(task)
    learned = learn_from_recordings(recordings, task=task)
    touching = next(
        f.id for f in contact.catalogue.formations if f.primitives and f.id != SEATED_ID
    )
    pose = [0.0, -0.02, 1.5707963, 0.0]
    rigid = DecPolicy(
        learned.commands,
        contact.catalogue,
        DecParams(period_s=0.005, goal_press=4.0),
        geometry=contact.geometry,
    )
    held = rigid.step(DecState(), 0.0, touching, (touching, SEATED_ID), pose)
    c = held.command
    assert held.compliant and c.selection == (1, 0, 0)
    assert c.frame_yaw == pytest.approx(1.5707963, abs=1e-6)  # along the hole's axis
    assert c.velocity[0] >= INTO_GOAL_MIN_SPEED and c.velocity[1:] == (0.0, 0.0)
    assert c.force == (0.0, 0.0, 0.0)
    # Off the contact again, on the way in: still compliant (not steered back onto it).
    again = rigid.step(held, 0.005, NO_CONTACT_ID, (NO_CONTACT_ID, SEATED_ID), pose)
    assert again.compliant and again.command.selection == (1, 0, 0)
    # Before any contact, and for a part let go at the goal (the spindle's): steered.
    fresh = rigid.step(DecState(), 0.0, NO_CONTACT_ID, (NO_CONTACT_ID, SEATED_ID), pose)
    assert not fresh.compliant and fresh.command.selection == (1, 1, 1)
    spindle_like = DecPolicy(
        learned.commands, contact.catalogue, DecParams(period_s=0.005), geometry=contact.geometry
    )
    other = spindle_like.step(DecState(), 0.0, touching, (touching, SEATED_ID), pose)
    assert not other.compliant and other.command.selection != (1, 0, 0)


def test_the_strategies_of_a_tasks_paths_are_named_from_its_recordings(peg_run):
    from hds_pbd.experiment.design import demonstrated_strategies

    _, task, recordings = peg_run
    learned = learn_from_recordings(recordings, task=task)
    shown = demonstrated_strategies(learned.demonstrations, recordings)
    assert set(shown) == {"straight-in-1", "straight-in-2"}
    assert {strategy for _, strategy in shown.values()} == {"straight-in"}


def test_a_task_directorys_run_needs_its_recordings_on_the_command_line(peg_run, capsys):
    d, task, _ = peg_run
    assert main(["execute", "--task", str(task), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--task" in err and "give --demos REC.csv" in err
    out = d / "exp"
    assert main(["experiment", "--task", str(task), "--trials", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--task" in err and "give --recordings REC.csv" in err
