"""Closed-loop execution: configuration, perturbations, planners, and runs on the Scorbot."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import hds_pbd.execution as execution_module
from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS
from hds_pbd.errors import InputError
from hds_pbd.execution import (
    Perturbation,
    Scenario,
    execute,
    learn_from_recordings,
    load_perturbation_distribution,
    load_scenario,
    make_planner,
    most_frequent_path,
    run_trial,
    sample_perturbation,
    without_loops,
)
from hds_pbd.planner import NoPathError
from hds_pbd.plant.dimensions import DIMENSIONS

CAT = load_spindle_catalogue()
ID = {f.label: f.id for f in CAT.formations}


@pytest.fixture(scope="module")
def learned():
    return learn_from_recordings()


def test_scenario_from_the_bundled_file_and_bad_fields(tmp_path):
    scenario = load_scenario()
    assert scenario == Scenario()  # the file states the defaults
    quick = load_scenario("quick")
    assert quick.run.time_limit_s == 20.0 and quick.run.goal_hold_s == 0.5
    assert load_scenario("quick", time_limit_s=3.0).run.time_limit_s == 3.0
    # The paper's loop: the default but for its restarts, support localiser and push.
    paper = load_scenario("paper")
    assert paper.planner.restart_s == math.inf and paper.controller.compression_gain == 0.0
    assert not paper.process_monitor.localise
    back = load_scenario("paper", restart_s=8.0, localise=True, compression_gain=600.0)
    assert back == scenario
    bad = tmp_path / "exec.yaml"
    bad.write_text("default:\n  periods:\n    monitor_period_s: -1\n")
    with pytest.raises(InputError, match="periods.monitor_period_s") as e:
        load_scenario(path=bad)
    assert str(bad) in str(e.value)
    bad.write_text("default:\n  speed: 2\n")
    with pytest.raises(InputError, match="default.speed"):
        load_scenario(path=bad)
    with pytest.raises(InputError, match="no scenario 'nope'"):
        load_scenario("nope")
    for field, value in (("undemonstrated", "nearest"), ("monitor", "psychic")):
        with pytest.raises(InputError, match=f"{field}: must be .* got '{value}'"):
            load_scenario(**{field: value})
    chosen = load_scenario(monitor="learned", undemonstrated="local")
    assert chosen.process_monitor.monitor == "learned"
    assert chosen.controller.undemonstrated == "local"
    bad.write_text("default: [1,\n")
    with pytest.raises(InputError, match="YAML"):
        load_scenario(path=bad)


def test_perturbations_are_seeded_and_within_their_bounds(tmp_path):
    dist = load_perturbation_distribution("default")
    draws = [sample_perturbation(dist, seed) for seed in range(200)]
    assert sample_perturbation(dist, 3) == draws[3]  # reproducible
    offsets = np.array([d.support_offset for d in draws])
    assert np.all(np.abs(offsets) <= 0.002) and offsets.std(axis=0).min() > 0.0008
    springs = np.array([d.spring_scale for d in draws])
    assert springs.min() >= 0.8 and springs.max() <= 1.2
    assert draws[0].pose_std[2] == pytest.approx(math.radians(0.5), rel=1e-3)
    assert draws[0].force_std == 0.2
    assert sample_perturbation(None, 5) == Perturbation(seed=5)
    # The shipped harsher distribution: wider bounds, the same noise.
    harsh_path = Path(execution_module.__file__).parent / "data" / "perturbations_harsh.yaml"
    harsh = [sample_perturbation(load_perturbation_distribution(harsh_path), s) for s in range(200)]
    offsets = np.array([d.support_offset for d in harsh])
    assert np.all(np.abs(offsets) <= 0.003) and np.abs(offsets).max() > 0.0025
    springs = np.array([d.spring_scale for d in harsh])
    assert springs.min() >= 0.6 and springs.max() <= 1.4 and springs.min() < 0.7
    assert harsh[0].force_std == 0.2
    held = np.array([d.grasp_offset for d in harsh])
    assert np.abs(held[:, :2]).max() <= 0.002 and np.abs(held[:, 2]).max() <= math.radians(2.0)
    assert np.abs(held[:, 2]).max() > math.radians(1.8)
    # The grasp's offset (1 mm, 1°), drawn after the rest: without it the others are the same.
    held = np.array([d.grasp_offset for d in draws])
    assert np.all(np.abs(held[:, :2]) <= 0.001) and held[:, :2].std(axis=0).min() > 0.0004
    assert np.abs(held[:, 2]).max() <= math.radians(1.0) and held[:, 2].std() > 0.008
    lines = (Path(execution_module.__file__).parent / "data" / "perturbations.yaml").read_text()
    no_grasp = tmp_path / "no_grasp.yaml"
    no_grasp.write_text("".join(ln for ln in lines.splitlines(True) if "grasp_" not in ln))
    without = [sample_perturbation(load_perturbation_distribution(no_grasp), s) for s in range(200)]
    for a, b in zip(draws, without):
        assert b.grasp_offset == (0.0, 0.0, 0.0)
        assert dataclasses.replace(a, grasp_offset=(0.0, 0.0, 0.0)) == b
    bad = tmp_path / "p.yaml"
    bad.write_text("grasp_yaw_rad: 0.01\n")  # a fixed value
    assert sample_perturbation(load_perturbation_distribution(bad), 0).grasp_offset[2] == 0.01
    bad.write_text("spring_scale: !Uniform {min: 1.2, max: 0.8}\n")
    with pytest.raises(InputError, match="spring_scale: needs min <= max"):
        load_perturbation_distribution(bad)
    bad.write_text("wind: 3\n")
    with pytest.raises(InputError, match="wind"):
        load_perturbation_distribution(bad)


def test_learned_commands_and_planners(learned):
    # Every event of every disposition's path has a demonstrated command.
    for name in ("time", "reliability", "effort", "even"):
        plan = make_planner(learned, name).plan(ID["no contact"])
        assert plan.path[0] == ID["no contact"] and plan.path[-1] == ID["seated"]
        for a, b in zip(plan.path, plan.path[1:]):
            assert learned.commands[(a, b)].demonstrated
    # A copied path: only its own events, so an event off it leaves no plan.
    assert without_loops(["2", "12", "2", "12", "153", "74", "20", "74", "1"]) == [
        "2",
        "12",
        "153",
        "74",
        "1",
    ]
    copy = most_frequent_path(learned)
    assert len(set(copy.split("-"))) == len(copy.split("-"))
    planner = make_planner(learned, path=copy)
    assert "-".join(planner.plan(copy.split("-")[0]).path) == copy
    with pytest.raises((NoPathError, KeyError)):
        planner.plan(ID["D-ab"])


def test_nominal_run_seats_the_spindle_along_its_plan(learned, tmp_path):
    planner = make_planner(learned, "time")
    scenario = load_scenario("quick")
    # Sensor noise seed 1, no perturbation: the time path (the direct head) goes as planned.
    result = execute(planner, learned.commands, scenario, perturbation=Perturbation(seed=1))
    assert result.success, result.summary()
    assert result.reason == "seated"
    assert result.path.split("-")[0] == ID["no contact"]
    assert result.realised_path.split("-")[-1] == ID["seated"]
    assert result.truth_path.split("-")[-1] == ID["seated"]
    assert 3 <= result.events == len(result.event_log)
    # Every planned state was reached, in order; a back-and-forth the monitor read on the
    # way (a-4+d-5 <-> a-4 as the head settles) was replanned from and gone on from.
    realised = iter(result.realised_path.split("-"))
    assert all(state in realised for state in result.path.split("-"))
    assert result.replans >= 1 and result.events > len(result.path.split("-")) - 1
    assert 5.0 < result.execution_time < scenario.run.time_limit_s
    assert result.max_force < scenario.run.max_force_n
    assert all(result.compute[k] > 0 for k in ("monitor", "planner", "dec", "controller"))
    assert result.compute_time < result.wall_time
    json.dumps(result.summary())  # JSON-ready
    tl = result.timeline
    assert list(tl.columns[:3]) == ["t", "formation", "truth"]
    assert tl["t"].is_monotonic_increasing


def test_a_sensor_fault_ends_the_run_with_its_reason(learned):
    planner = make_planner(learned, "time")
    scenario = load_scenario("quick", time_limit_s=1.0)
    result = execute(
        planner, learned.commands, scenario, perturbation=Perturbation(sensor_fault_s=0.3)
    )
    assert not result.success and result.reason == "sensor fault"
    assert result.execution_time == pytest.approx(0.3, abs=0.02)


@pytest.mark.parametrize(
    ("fault_s", "reason", "end_s"), [(0.15, "sensor fault", 0.15), (None, "time limit", 0.3)]
)
def test_the_simulators_monitor_ends_a_run_with_its_reason(
    learned, monkeypatch, fault_s, reason, end_s
):
    from pydrake.systems.analysis import Simulator, SimulatorStatus

    statuses = []
    advance = Simulator.AdvanceTo

    def recorded(self, t):
        statuses.append(advance(self, t))
        return statuses[-1]

    monkeypatch.setattr(Simulator, "AdvanceTo", recorded)
    planner = make_planner(learned, "time")
    scenario = load_scenario("quick", time_limit_s=0.3)
    result = execute(
        planner, learned.commands, scenario, perturbation=Perturbation(sensor_fault_s=fault_s)
    )
    assert result.reason == reason and not result.success
    # Every check time but the last reached its boundary; the last ended the run there,
    # through Simulator.set_monitor, the reason its message.
    ReturnReason = SimulatorStatus.ReturnReason
    assert [s.reason() for s in statuses[:-1]] == [ReturnReason.kReachedBoundaryTime] * (
        len(statuses) - 1
    )
    last = statuses[-1]
    assert last.reason() == ReturnReason.kReachedTerminationCondition
    assert last.message() == reason and last.system().get_name() == "execution"
    assert last.return_time() == pytest.approx(end_s, abs=1e-9)
    assert result.timeline["t"].iloc[-1] == pytest.approx(end_s, abs=1e-9)


def test_a_grasp_offset_reaches_the_simulated_arm(learned):
    # Held 3 mm along its axis and turned 2° from the grasp the controller assumes: with
    # exact sensors the spindle is sensed that far from the start pose at once.
    planner = make_planner(learned, "time")
    scenario = load_scenario("quick", time_limit_s=0.1, check_s=0.01)
    offset = (0.003, 0.0, math.radians(2.0))
    result = execute(
        planner,
        learned.commands,
        scenario,
        perturbation=Perturbation(grasp_offset=offset, pose_std=(0.0,) * 4, force_std=0.0),
    )
    first = result.timeline.iloc[0]
    start = DIMENSIONS.start_pose
    assert first["x"] - start[0] == pytest.approx(offset[0], abs=2e-4)
    assert first["theta"] - start[2] == pytest.approx(offset[2], abs=2e-3)
    assert result.reason == "time limit"


class _LostMonitor:
    """A monitor that reports a formation the task graph does not know after 0.2 s."""

    def __init__(self, inner):
        self._inner = inner

    def initial_state(self):
        return self._inner.initial_state()

    def step(self, state, t, pose, forces):
        new = self._inner.step(state, t, pose, forces)
        return dataclasses.replace(new, current="lost") if t >= 0.2 else new


def test_a_monitor_that_loses_the_state_ends_the_run_with_no_plan(learned):
    from hds_pbd.contact.monitors import make_monitor

    planner = make_planner(learned, "time")
    scenario = load_scenario("quick", time_limit_s=1.0)
    lost = _LostMonitor(make_monitor("geometric"))
    result = execute(planner, learned.commands, scenario, monitor=lost)
    assert not result.success and result.reason.startswith("no plan from")
    assert result.execution_time < 0.5


def test_run_trial_row_and_logs(tmp_path):
    row = run_trial(
        {
            "path_name": "time",
            "trial": 3,
            "seed": 11,
            "config": {"time_limit_s": 0.5},
            "log_dir": str(tmp_path / "log"),
        }
    )
    assert row["path_name"] == "time" and row["trial"] == 3 and row["seed"] == 11
    assert row["success"] is False and row["reason"] == "time limit"
    assert row["execution_time"] == pytest.approx(0.5)
    json.dumps(row)
    assert (tmp_path / "log" / "events.csv").exists()
    assert (tmp_path / "log" / "timeline.csv").read_text().startswith("t,formation,truth")


def test_run_trial_reads_the_demonstrations_with_its_demo_monitor():
    """``demo_monitor`` reads the demonstrations (so the plan), the scenario's monitor runs
    in the loop: a trial plans the path that its demo_monitor's reading of the bundled
    recordings teaches (by default the loop's monitor's, learned)."""
    spec = {"path_name": "time", "trial": 0, "seed": 1, "config": {"time_limit_s": 0.2}}
    scenario = load_scenario()
    planned, labels = {}, {}
    for monitor in MONITOR_KINDS:
        speed_scale = scenario.controller.speed_scale
        learned = execution_module._cached_learned(None, None, monitor, speed_scale)
        planner = make_planner(
            learned,
            "time",
            exploration=scenario.planner.exploration,
            cost_model=scenario.planner.cost_model,
        )
        planned[monitor] = "-".join(planner.plan(learned.task.start).path)
        labels[monitor] = learned.labels
        row = run_trial({**spec, "demo_monitor": monitor})
        assert row["path"] == planned[monitor] and row["reason"] == "time limit"
    assert labels["learned"] != labels["geometric"]
    assert run_trial(spec)["path"] == planned[DEFAULT_MONITOR]
    with pytest.raises(InputError, match="demo_monitor = 'magic': unknown monitor"):
        run_trial({**spec, "demo_monitor": "magic"})


def test_run_trial_draws_the_scenarios_perturbations_unless_given_a_file(tmp_path, monkeypatch):
    """A perturbation file (``perturb``, the CLI's ``--perturb``) replaces the scenario's
    own perturbations; without one the trial draws from the scenario's, and a scenario
    without any runs unperturbed."""
    import hds_pbd.station.scenario as scenario_module

    scenarios = tmp_path / "execution.yaml"
    scenarios.write_text(
        scenario_module.EXECUTION_SCENARIOS.read_text()
        + "\nstressed:\n  perturbations:\n"
        + "    spring_scale: !Deterministic {value: 1.3}\n"
        + "    support_offset_m: [0.001, -0.001]\n"
    )
    monkeypatch.setattr(scenario_module, "EXECUTION_SCENARIOS", scenarios)
    spec = {"path_name": "time", "trial": 0, "seed": 1, "config": {"time_limit_s": 0.05}}
    own = run_trial({**spec, "scenario": "stressed"})["perturbation"]
    assert own == Perturbation(support_offset=(0.001, -0.001), spring_scale=1.3, seed=1).as_dict()
    given = run_trial({**spec, "scenario": "stressed", "perturb": "default"})["perturbation"]
    default = sample_perturbation(load_perturbation_distribution("default"), 1)
    assert given == default.as_dict()
    assert run_trial(spec)["perturbation"] == Perturbation(seed=1).as_dict()


def test_run_trial_plans_from_the_demonstrations_file_it_is_given(tmp_path):
    """``demos`` replaces the paths the recordings teach (an experiment's --demos), so the
    trial plans what the experiment's table says it planned."""
    spec = {"path_name": "time", "trial": 0, "seed": 1, "config": {"time_limit_s": 0.2}}
    demos = tmp_path / "demos.csv"
    demos.write_text(
        "demo,step,state,time,length\n"
        + "".join(
            f"d{k},{i},{s},{i}.0,{'' if i == 0 else 0.05}\n"
            for k in range(2)
            for i, s in enumerate(["2", "62", "20", "1"])
        )
    )
    row = run_trial({**spec, "demos": str(demos)})
    assert row["path"] == "2-62-20-1" and row["reason"] == "time limit"
    assert run_trial(spec)["path"] == "2-33-62-20-61-1"  # what the bundled recordings teach
    with pytest.raises(InputError, match="nowhere.csv"):
        run_trial({**spec, "demos": str(tmp_path / "nowhere.csv")})


def test_execute_command_line(tmp_path, capsys):
    from hds_pbd.cli import main

    log = tmp_path / "log"
    argv = ["execute", "--time-limit", "0.3", "--json", "--quiet", "--log-dir", str(log)]
    assert main([*argv, "--disposition", "effort", "--perturb", "default", "--seed", "4"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("success", "reason", "execution_time", "events", "replans", "compute_time"):
        assert key in out
    assert out["path"].startswith(ID["no contact"] + "-") and out["reason"] == "time limit"
    assert out["perturbation"]["seed"] == 4 and out["perturbation"]["force_std"] == 0.2
    assert (log / "timeline.csv").exists()
    assert main(["execute", "--path", "2-999-1"]) == 2
    err = capsys.readouterr().err
    assert "--path" in err and "999" in err
    assert main(["execute", "--demos", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err


class _FailingMonitor(_LostMonitor):
    """A monitor whose update raises after 0.2 s (a fault inside the simulation)."""

    def step(self, state, t, pose, forces):
        if t >= 0.2:
            raise RuntimeError("monitor fault for the test")
        return self._inner.step(state, t, pose, forces)


def test_a_fault_inside_the_simulation_ends_the_run_with_its_reason(learned):
    from hds_pbd.contact.monitors import make_monitor

    planner = make_planner(learned, "time")
    scenario = load_scenario("quick", time_limit_s=1.0)
    failing = _FailingMonitor(make_monitor("geometric"))
    result = execute(planner, learned.commands, scenario, monitor=failing)
    assert not result.success
    assert result.reason.startswith("simulation fault: RuntimeError")
    assert "monitor fault for the test" in result.reason
    assert result.execution_time < 0.3


def test_execute_refuses_a_meshcat_replay_under_no_network(tmp_path, capsys):
    import os

    from hds_pbd.cli import main

    out = tmp_path / "replay.html"
    argv = ["execute", "--time-limit", "0.2", "--quiet", "--meshcat-html", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "DRAKE_ALLOW_NETWORK=meshcat" in err and "localhost" in err
    assert not out.exists() and os.environ["DRAKE_ALLOW_NETWORK"] == "none"  # not lifted


def test_execute_writes_a_meshcat_replay(tmp_path, capsys, monkeypatch):
    import os

    from hds_pbd.cli import main

    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "meshcat")  # the local server, nothing else
    out = tmp_path / "replay.html"
    argv = ["execute", "--time-limit", "0.2", "--quiet", "--meshcat-html", str(out)]
    assert main(argv) == 0
    assert "time limit" in capsys.readouterr().out
    text = out.read_text()
    assert text.startswith("<!DOCTYPE html>") or "<html" in text[:200].lower()
    assert len(text) > 100_000  # the scene and its animation are inlined
    assert os.environ["DRAKE_ALLOW_NETWORK"] == "meshcat"  # as it was


def test_compose_execution_script_runs(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    done = subprocess.run(
        [
            sys.executable,
            str(root / "scripts" / "compose_execution.py"),
            "--duration",
            "0.5",
            "--render",
            str(tmp_path / "loop.svg"),
        ],
        capture_output=True,
        text=True,
        env=dict(os.environ, DRAKE_ALLOW_NETWORK="none"),
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[1] == "plan: 2-33-62-20-61-1"
    assert lines[-2].startswith("0.5 s simulated") and lines[-2].endswith("now in no contact")
    # No contact yet: the localiser holds its prior (1.15 mm, a uniform ±2 mm's), grown by
    # its drift (0.2 mm per √s) over 0.5 s: √(1.155² + 0.2² × 0.5) = 1.16 mm.
    assert lines[-1] == "supports' offset estimated at (0.00, 0.00) mm ± 1.16 mm"
    assert any((tmp_path / name).exists() for name in ("loop.svg", "loop.dot"))


def test_the_support_localiser_finds_the_supports_offset_in_a_run(learned):
    # The demonstrations' contacts sink in (a corner on the rebate's wall by ~0.6 mm):
    # that is what the localiser expects of them.
    assert learned.gaps[(ID["a-4+d-5"], "a-4")] == pytest.approx(-0.0006, abs=0.0002)
    offset = (0.0015, -0.0010)
    scenario = load_scenario("quick", localise=True, time_limit_s=9.0)
    planner = make_planner(learned, "time")  # the direct head: into the rebate soonest
    result = execute(
        planner,
        learned.commands,
        scenario,
        perturbation=Perturbation(support_offset=offset, seed=1),
        contact_gaps=learned.gaps,
    )
    assert result.reason != "sensor fault" and not result.reason.startswith("simulation")
    assert result.compute["localiser"] > 0
    # By 9 s the head has been in the left rebate against its wall and its upper side.
    assert ID["a-4+d-5"] in result.realised_path.split("-")
    np.testing.assert_allclose(result.support_offset, offset, atol=0.0005)
    json.dumps(result.summary())


def test_execution_diagram_with_and_without_the_localiser(learned):
    from hds_pbd.execution import MakeExecutionDiagram

    planner = make_planner(learned, "time")
    for localise in (False, True):
        scenario = load_scenario("quick", localise=localise)
        diagram, h = MakeExecutionDiagram(scenario, planner, learned.commands)
        names = {diagram.GetSystems()[i].get_name() for i in range(len(diagram.GetSystems()))}
        assert ("localiser" in names) is localise
        assert (h.localiser is not None) is localise
        # The ground-truth labeller scores from outside: no Python system costs a step.
        assert "truth" not in names and hasattr(h.truth, "formation")
    with pytest.raises(InputError, match="process_monitor.localise: must be true or false"):
        load_scenario(localise="yes")
    assert load_scenario().controller.reach_m == 0.01
    assert math.isinf(load_scenario(reach_m=math.inf).controller.reach_m)  # off
    with pytest.raises(InputError, match="reach_m: must be a positive number"):
        load_scenario(reach_m=0.0)


def test_restart_config_reaches_the_planner_and_is_checked(learned):
    from hds_pbd.execution import MakeExecutionDiagram

    planner = load_scenario().planner
    assert (planner.restart_s, planner.max_restarts) == (8.0, 2)
    assert math.isinf(load_scenario(restart_s=math.inf).planner.restart_s)  # never
    for bad in (0.0, -1.0, "soon"):
        with pytest.raises(InputError, match="restart_s: must be a positive number"):
            load_scenario(restart_s=bad)
    for bad in (-1, 1.5, True):
        with pytest.raises(InputError, match="max_restarts: must be a whole number"):
            load_scenario(max_restarts=bad)
    quick = load_scenario("quick", restart_s=3.0, max_restarts=1)
    _, h = MakeExecutionDiagram(quick, make_planner(learned, "time"), learned.commands)
    assert h.planner.restart_after_s == 3.0 and h.planner.max_restarts == 1


def test_the_loop_reads_each_sensor_once_a_period(learned, monkeypatch):
    """Every block updates in one pass with the plant's step (the controller and localiser
    too), so each sensor is computed once per 5 ms period, not again after the step."""
    from pydrake.systems.analysis import Simulator

    from hds_pbd.execution import MakeExecutionDiagram
    from hds_pbd.plant.sensors import SpindlePoseSensor, SupportForceSensor

    calls = {"pose": [], "forces": []}
    for key, cls, name in (
        ("pose", SpindlePoseSensor, "_calc_measured"),
        ("forces", SupportForceSensor, "_calc_both"),
    ):
        original = getattr(cls, name)

        def counted(self, context, output, original=original, key=key):
            calls[key].append(round(context.get_time(), 6))
            return original(self, context, output)

        monkeypatch.setattr(cls, name, counted)
    scenario = load_scenario("quick")
    diagram, h = MakeExecutionDiagram(scenario, make_planner(learned, "time"), learned.commands)
    sim = Simulator(diagram)
    sim.Initialize()
    calls["pose"].clear()
    calls["forces"].clear()
    sim.AdvanceTo(0.1)
    periods = [round(k * scenario.periods.monitor_period_s, 6) for k in range(20)]  # 0.1: next
    assert calls["pose"] == periods
    assert calls["forces"] == periods


def test_execute_plans_with_exploration_only_when_asked_for(tmp_path):
    from types import SimpleNamespace

    from hds_pbd.cli import _build_parser as build_parser
    from hds_pbd.demos import parse_demonstrations
    from hds_pbd.execution import make_planner
    from hds_pbd.task import load_task
    from tests.helpers import DEMOS_CSV, write_example

    demos_path, task_path = write_example(tmp_path)
    task = load_task(task_path)
    demos = parse_demonstrations(DEMOS_CSV, source=demos_path, task=task)
    learned = SimpleNamespace(task=task, demonstrations=demos)
    # Exploration off (W_u = 1000): the demonstrated A-B-G; on (0.3): the shortcut A-G.
    assert make_planner(learned, "even").plan("A").path == ("A", "B", "G")
    assert make_planner(learned, "even", exploration=True).plan("A").path == ("A", "G")
    parser = build_parser()
    assert parser.parse_args(["execute"]).explore is False
    assert parser.parse_args(["execute", "--explore"]).explore is True


def test_trial_spec_from_an_experiments_dict():
    from hds_pbd.execution import TrialSpec

    spec = {
        "path_name": "copy",
        "trial": "3",
        "seed": 7,
        "path": "2-62-20-1",
        "perturb": "default",
        "recordings": ["a.csv", "b.csv"],
        "config": {"time_limit_s": 5.0, "monitor": "geometric"},
        "weights": None,  # the experiment's own bookkeeping: left out
        "planned_path": "2-62-20-1",
        "log_dir": "logs/copy/trial000",
        "replay": 1,
    }
    typed = TrialSpec.from_dict(spec)
    assert typed == TrialSpec(
        path_name="copy",
        trial=3,
        seed=7,
        path="2-62-20-1",
        perturb="default",
        recordings=("a.csv", "b.csv"),
        config=(("time_limit_s", 5.0), ("monitor", "geometric")),
        log_dir="logs/copy/trial000",
        replay=True,
    )
    assert TrialSpec.from_dict({"disposition": "time"}).path_name == "time"
    assert TrialSpec.from_dict({}) == TrialSpec()
    assert TrialSpec.from_dict({"recordings": []}).recordings is None


def test_monitor_agreement_counts_the_checks_at_which_the_monitor_read_the_truth():
    import pandas as pd

    from hds_pbd.execution import monitor_agreement

    timeline = pd.DataFrame(
        {"formation": ["2", "2", "12", "12", "1"], "truth": ["2", "12", "12", "153", "1"]}
    )
    assert monitor_agreement(timeline) == pytest.approx(3 / 5)
    assert math.isnan(monitor_agreement(timeline.iloc[:0]))
