"""``hds-pbd experiment`` end to end with a cheap trial function, resumption and refusals."""

import argparse
import json

import pandas as pd
import pytest

from hds_pbd.cli.experiment import (
    add_experiment_parser,
    experiment_paths,
    most_frequent_demonstration,
    run_experiment_command,
    trial_seed,
    without_loops,
)
from hds_pbd.demos import load_demonstrations
from hds_pbd.errors import InputError
from hds_pbd.task import load_task
from tests.helpers import write_example


def _parse(argv):
    parser = argparse.ArgumentParser(prog="hds-pbd")
    add_experiment_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["experiment", *argv])


@pytest.fixture
def example(tmp_path):
    demos, task = write_example(tmp_path)
    return demos, task


def _argv(example, out, *more):
    demos, task = example
    return [
        "--out",
        str(out),
        "--demos",
        demos,
        "--task",
        task,
        "--dispositions",
        "time,effort",
        "--trials",
        "3",
        "--workers",
        "2",
        "--trial-fn",
        "tests.experiment_trials:fake_trial",
        "--no-progress",
        *more,
    ]


def test_a_small_experiment_end_to_end(example, tmp_path):
    out = tmp_path / "exp"
    args = _parse(_argv(example, out))
    assert args.run is run_experiment_command
    text = run_experiment_command(args)
    results = pd.read_csv(out / "results.csv")
    assert sorted(set(results["path_name"])) == ["copy", "effort", "time"]
    assert len(results) == 9 and not results["infra_failure"].any()
    for name in ("report.md", "report.html", "graph_a.png", "summary.csv", "experiment.json"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    for name in ("time", "effort", "copy"):  # trial 0 of each path is logged, replay too
        assert (out / "logs" / name / "trial000" / "timeline.csv").is_file()
        assert (out / "timelines" / f"{name}.png").is_file()
        assert (out / "replays" / f"{name}.html").read_text().count(name) == 1
        assert f"(replays/{name}.html)" in report
    lines = text.splitlines()
    assert lines[0].split()[:2] == ["path", "name"]
    assert [ln.split()[0] for ln in lines[1:4]] == ["time", "effort", "copy"]
    assert lines[3].split()[1] == "A-B-G"  # the most frequent demonstration
    assert f"wrote {out / 'report.md'}" in text
    # Trial k has one seed on every path; the seeds differ between trials.
    seeds = results.pivot(index="trial", columns="path_name", values="seed")
    assert (seeds.nunique(axis=1) == 1).all() and seeds["time"].is_unique


def test_running_again_resumes_and_refuses_other_settings(example, tmp_path):
    out = tmp_path / "exp"
    run_experiment_command(_parse([*_argv(example, out), "--workers", "0"]))
    first = pd.read_csv(out / "results.csv")
    run_experiment_command(_parse([*_argv(example, out), "--workers", "0"]))  # nothing to do
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv"), first)
    run_experiment_command(_parse([*_argv(example, out), "--trials", "4", "--workers", "0"]))
    more = pd.read_csv(out / "results.csv")
    assert len(more) == 12
    pd.testing.assert_frame_equal(more.head(9), first)  # the first 9 rows untouched
    with pytest.raises(InputError, match="--seed = 5: .* holds trials run with seed = 0"):
        run_experiment_command(_parse([*_argv(example, out), "--seed", "5"]))
    with pytest.raises(InputError, match="--demo-monitor = 'geometric': .* demo_monitor = 'lea"):
        run_experiment_command(_parse([*_argv(example, out), "--demo-monitor", "geometric"]))


def test_the_demonstrations_monitor_reaches_every_trial(example, tmp_path):
    from hds_pbd.cli.experiment import experiment_specs

    out = tmp_path / "exp"
    run_experiment_command(_parse([*_argv(example, out), "--demo-monitor", "geometric"]))
    settings = json.loads((out / "experiment.json").read_text())
    assert settings["demo_monitor"] == "geometric" and settings["monitor"] == "learned"
    specs = experiment_specs({"time": "A-B-G"}, trials=2, seed=0, settings=settings)
    assert [s["demo_monitor"] for s in specs] == ["geometric", "geometric"]
    assert [s["config"]["monitor"] for s in specs] == ["learned", "learned"]
    # The loop's monitor reads the demonstrations too unless told otherwise.
    other = tmp_path / "exp2"
    run_experiment_command(_parse([*_argv(example, other), "--monitor", "geometric"]))
    settings = json.loads((other / "experiment.json").read_text())
    assert settings["demo_monitor"] == settings["monitor"] == "geometric"
    report = (other / "report.md").read_text()
    assert "Process Monitor `geometric` in the loop, `geometric` reading the demonstrations" in (
        report
    )
    assert all(s["demos"] == settings["demos"] for s in specs)


def test_each_shipped_path_is_named_by_its_strategies_and_deciding_terms(tmp_path):
    from hds_pbd.cli.experiment import (
        _default_demos,
        demonstrated_strategies,
        experiment_paths,
        path_stories,
    )
    from hds_pbd.contact.formations import spindle_task_path
    from hds_pbd.task import load_task

    task = load_task(spindle_task_path())
    demos = load_demonstrations(_default_demos(tmp_path, "geometric"), task)
    shown = demonstrated_strategies(demos)
    assert set(shown) == {f"demo{k}" for k in range(1, 7)}
    assert shown["demo4"][1] == "head=delayed,body=direct-body"
    paths = experiment_paths(demos, task, dispositions=("time", "reliability"))
    stories = {s.name: s for s in path_stories(task, demos, paths, "path-length")}
    assert set(stories) == {"time", "reliability", "copy"}
    for story in stories.values():
        assert story.path == paths[story.name]
        assert story.head != "?" and story.body != "?"
    if paths["time"] != paths["reliability"]:
        assert stories["time"].decided.startswith(f"over {paths['reliability']}")


def test_the_shipped_recordings_are_learned_by_the_demonstrations_monitor(tmp_path):
    from hds_pbd.cli.experiment import _default_demos

    paths = {}
    for monitor in ("geometric", "learned"):
        (tmp_path / monitor).mkdir()
        demos = load_demonstrations(_default_demos(tmp_path / monitor, monitor))
        paths[monitor] = {d.name: "-".join(d.path) for d in demos.demos}
    assert paths["geometric"]["demo2"] == "2-62-20-1"
    assert sorted(paths["learned"]) == sorted(paths["geometric"])
    assert paths["learned"] != paths["geometric"]


@pytest.mark.parametrize(
    "more,message",
    [
        (["--trials", "0"], "--trials = '0': must be in [1, 10000]"),
        (["--workers", "x"], "--workers = 'x': not an integer"),
        (["--time-limit", "-1"], "--time-limit = '-1': must be finite and > 0"),
        (["--dispositions", "time,bold"], "--dispositions = 'bold': unknown disposition"),
        (["--perturb", "/no/such.yaml"], "--perturb = '/no/such.yaml': no such perturbation"),
        (["--trial-fn", "no_such_module:f"], "--trial-fn = 'no_such_module:f': cannot import"),
        (["--trial-fn", "tests.experiment_trials"], "expected MODULE:FUNCTION"),
    ],
)
def test_bad_options_are_one_input_error(example, tmp_path, more, message):
    with pytest.raises(InputError) as e:
        run_experiment_command(_parse([*_argv(example, tmp_path / "exp"), *more]))
    assert message in str(e.value)


def test_experiment_paths_and_the_copy_baseline(example):
    demos_path, task_path = example
    task = load_task(task_path)
    demos = load_demonstrations(demos_path, task)
    assert most_frequent_demonstration(demos) == ("A", "B", "G")
    paths = experiment_paths(demos, task, dispositions=["time", "even"])
    assert list(paths) == ["time", "even", "copy"]
    assert paths["copy"] == "A-B-G"
    assert all(p.startswith("A-") and p.endswith("-G") for p in paths.values())


def test_experiment_plans_and_runs_with_exploration_only_when_asked_for(example):
    from hds_pbd.cli.experiment import add_experiment_parser, experiment_specs

    demos_path, task_path = example
    task = load_task(task_path)
    demos = load_demonstrations(demos_path, task)
    assert experiment_paths(demos, task, dispositions=["even"], copy=False) == {"even": "A-B-G"}
    assert experiment_paths(demos, task, dispositions=["even"], copy=False, w_u=0.3) == {
        "even": "A-G"
    }
    settings = {"time_limit": 5.0, "cost_model": "path-length", "monitor": "geometric"}
    for explore, w_u in ((False, 1000), (True, 0.3)):
        (spec,) = experiment_specs(
            {"even": "A-B-G"}, trials=1, seed=0, settings={**settings, "explore": explore}
        )
        assert spec["weights"]["u"] == w_u and spec["config"]["exploration"] is explore
    import argparse

    sub = argparse.ArgumentParser().add_subparsers()
    parser = add_experiment_parser(sub)
    assert parser.parse_args(["--trials", "1", "--out", "x"]).explore is False
    assert parser.parse_args(["--trials", "1", "--out", "x", "--explore"]).explore is True


def test_copy_cuts_loops_as_the_execution_does():
    from hds_pbd import execution

    path = "2-12-2-12-153-74-62-20-74-120-20-87-1".split("-")
    assert (
        list(without_loops(path))
        == execution.without_loops(path)
        == [
            "2",
            "12",
            "153",
            "74",
            "120",
            "20",
            "87",
            "1",
        ]
    )


def test_trial_seeds_are_fixed_and_distinct():
    assert trial_seed(0, 3) == trial_seed(0, 3)
    assert len({trial_seed(b, k) for b in range(3) for k in range(50)}) == 150


def test_no_copy_leaves_the_baseline_out(example, tmp_path):
    out = tmp_path / "exp"
    argv = _argv(example, out, "--no-copy", "--no-replays")
    argv[argv.index("--trials") + 1] = "1"
    run_experiment_command(_parse(argv))
    results = pd.read_csv(out / "results.csv")
    assert sorted(set(results["path_name"])) == ["effort", "time"]
    assert not (out / "replays").exists()
    assert "Meshcat replay" not in (out / "report.md").read_text()


def test_the_execution_scenario_reaches_every_trial_and_is_checked(example, tmp_path):
    from hds_pbd.cli.experiment import experiment_specs

    out = tmp_path / "exp"
    with pytest.raises(InputError, match=r"--scenario = 'nope': no scenario 'nope' \(known:"):
        run_experiment_command(_parse([*_argv(example, out), "--scenario", "nope"]))
    assert not (out / "results.csv").exists()
    run_experiment_command(_parse([*_argv(example, out), "--scenario", "paper"]))
    settings = json.loads((out / "experiment.json").read_text())
    assert settings["scenario"] == "paper"
    assert "execution scenario `paper`" in (out / "report.md").read_text()
    specs = experiment_specs({"time": "A-B-G"}, trials=2, seed=0, settings=settings)
    assert [s["scenario"] for s in specs] == ["paper", "paper"]
    with pytest.raises(InputError, match="--scenario = 'default': .* scenario = 'paper'"):
        run_experiment_command(_parse([*_argv(example, out)]))
    # Without --scenario the trials run the default one.
    assert _parse(_argv(example, out)).scenario == "default"


def test_a_scenarios_own_perturbations_are_drawn_unless_perturb_is_given(
    example, tmp_path, monkeypatch
):
    import hds_pbd.station.scenario as scenario_module
    from hds_pbd.cli.experiment import experiment_specs

    scenarios = tmp_path / "execution.yaml"
    scenarios.write_text(
        scenario_module.EXECUTION_SCENARIOS.read_text()
        + "\nstressed:\n  perturbations:\n    spring_scale: !Uniform {min: 0.6, max: 1.4}\n"
    )
    monkeypatch.setattr(scenario_module, "EXECUTION_SCENARIOS", scenarios)
    settings = {}
    for name, more in (
        ("own", ["--scenario", "stressed"]),
        ("file", ["--scenario", "stressed", "--perturb", "default"]),
        ("bundled", ["--scenario", "paper"]),
    ):
        out = tmp_path / name
        run_experiment_command(_parse([*_argv(example, out), "--workers", "0", *more]))
        settings[name] = json.loads((out / "experiment.json").read_text())
    # The scenario's own: no file; the trials draw from the scenario (perturb None).
    assert settings["own"]["perturb"] is None
    assert "perturbations of scenario `stressed`" in (tmp_path / "own" / "report.md").read_text()
    specs = experiment_specs({"time": "A-B-G"}, trials=1, seed=0, settings=settings["own"])
    assert specs[0]["perturb"] is None and specs[0]["scenario"] == "stressed"
    # --perturb replaces them; a scenario without any draws from the bundled file, as before.
    assert settings["file"]["perturb"] == settings["bundled"]["perturb"] == "default"
    digests = {name: s["perturb_sha256"] for name, s in settings.items()}
    assert digests["file"] == digests["bundled"] != digests["own"]


def test_a_perturbation_file_whose_contents_changed_is_refused_on_resume(example, tmp_path):
    out = tmp_path / "exp"
    dist = tmp_path / "p.yaml"
    dist.write_text("spring_scale: !Uniform {min: 0.9, max: 1.1}\n")
    run_experiment_command(_parse([*_argv(example, out), "--perturb", str(dist)]))
    assert json.loads((out / "experiment.json").read_text())["perturb_sha256"]
    run_experiment_command(_parse([*_argv(example, out), "--perturb", str(dist)]))  # same
    dist.write_text("spring_scale: !Uniform {min: 0.5, max: 1.5}\n")
    with pytest.raises(InputError, match="--perturb = .*: .*exp holds trials drawn from other"):
        run_experiment_command(_parse([*_argv(example, out), "--perturb", str(dist)]))
