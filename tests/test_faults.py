"""Fault injection over every subcommand: a careless or hostile user, a full disk, a kill.

Each case checks what the issue "nothing lost, nothing unbounded" asks: the exit status (2
for every input or environment error, never 3, never 0 after infrastructure failures), one
line on stderr without a traceback, the inputs unchanged, an earlier output intact on
failure, memory bounded (``resource.setrlimit`` in a subprocess), and, when the experiment
is killed, no worker left running.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from hds_pbd.cli import main
from hds_pbd.demonstrator import default_demonstrations_dir
from tests.helpers import DEMOS_CSV, write_example

REPO = Path(__file__).resolve().parent.parent
HDS_PBD = [sys.executable, "-m", "hds_pbd.cli"]


# --------------------------------------------------------------------------- helpers


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """``hds-pbd ARGV`` in this process: (status, stdout, stderr)."""
    code = main([str(a) for a in argv])
    got = capsys.readouterr()
    return code, got.out, got.err


def refused(capsys, *argv: str, match: str = "") -> str:
    """Run ``argv``; assert exit 2 with one stderr line (no traceback), nothing on stdout."""
    code, out, err = run(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("hds-pbd: error: "), err
    assert "Traceback" not in err and "internal error" not in err
    assert out == ""
    assert match in lines[0], lines[0]
    return lines[0]


def _limited(mb: int):
    def pre() -> None:
        limit = mb * 2**20
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    return pre


def run_limited(*argv: str, mb: int = 1024, timeout: float = 60) -> subprocess.CompletedProcess:
    """``hds-pbd ARGV`` in a subprocess whose address space is at most ``mb`` MiB."""
    env = {**os.environ, "DRAKE_ALLOW_NETWORK": "none", "MPLBACKEND": "Agg"}
    return subprocess.run(
        [*HDS_PBD, *argv],
        preexec_fn=_limited(mb),
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
        env=env,
    )


@pytest.fixture(scope="module")
def recording_text() -> str:
    """A short real recording (its header and 400 samples of a bundled demonstration)."""
    lines = (default_demonstrations_dir() / "demo2.csv").read_text().splitlines()
    return "\n".join(lines[:402]) + "\n"


@pytest.fixture
def rec(tmp_path, recording_text) -> Path:
    path = tmp_path / "r.csv"
    path.write_text(recording_text)
    return path


def _with_cell(text: str, column: str, value: str, row: int = 5) -> str:
    """``text`` (a recording) with one cell of data row ``row`` replaced."""
    lines = text.splitlines()
    header = lines[1].split(",")
    cells = lines[1 + row].split(",")
    cells[header.index(column)] = value
    lines[1 + row] = ",".join(cells)
    return "\n".join(lines) + "\n"


def _with_header(text: str, **changes) -> str:
    first, rest = text.split("\n", 1)
    header = json.loads(first[2:])
    header.update(changes)
    return "# " + json.dumps(header) + "\n" + rest


# --------------------------------------------------------------------------- learn


def test_learn_refuses_to_overwrite_its_input(capsys, rec, monkeypatch):
    before = rec.read_bytes()
    refused(capsys, "learn", rec, "--out", rec, match="is also an input")
    monkeypatch.chdir(rec.parent)
    refused(capsys, "learn", "r.csv", "--out", "./r.csv", match="is also an input")
    assert rec.read_bytes() == before


def test_a_failed_learn_leaves_the_earlier_output_intact(capsys, rec, tmp_path):
    out = tmp_path / "demos.csv"
    out.write_text(DEMOS_CSV)
    bad_task = tmp_path / "task.yaml"
    write_example(tmp_path)  # a task without the spindle's states
    refused(capsys, "learn", rec, "--out", out, "--task", bad_task, match="not in the task")
    assert out.read_text() == DEMOS_CSV
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demos.csv", "r.csv", "task.yaml"]


@pytest.mark.parametrize(
    "column, value, match",
    [
        ("fl_y", "1e300", "fl_y = '1e300': must be in [-100000, 100000] N"),
        ("x", "1e300", "x = '1e300': must be in [-10, 10] m"),
        ("theta", "nan", "theta = 'nan': must be finite"),
    ],
)
def test_numbers_out_of_range_are_refused_by_learn_and_monitor(
    capsys, rec, recording_text, tmp_path, column, value, match
):
    rec.write_text(_with_cell(recording_text, column, value))
    line = refused(capsys, "learn", rec, "--out", tmp_path / "d.csv", match=match)
    assert f"{rec}:7:" in line  # the file and its line
    refused(capsys, "monitor", rec, match=match)
    assert not (tmp_path / "d.csv").exists()


@pytest.mark.parametrize(
    "noise, match",
    [
        (5, "header.noise = 5: must be a mapping"),
        ({"force_std": 1e300}, "header.noise.force_std = 1e+300: must be in [0, 100] N"),
        ({"pose_std": [0, 0, 0]}, "header.noise.pose_std"),
    ],
)
def test_a_bad_noise_header_is_refused(capsys, rec, recording_text, tmp_path, noise, match):
    rec.write_text(_with_header(recording_text, noise=noise))
    refused(capsys, "learn", rec, "--out", tmp_path / "d.csv", match=match)


def test_a_csv_field_over_the_limit_is_refused(capsys, rec, recording_text, tmp_path):
    rec.write_text(_with_cell(recording_text, "truth", '"' + "9" * 200_000 + '"'))
    refused(capsys, "learn", rec, "--out", tmp_path / "d.csv", match="broken CSV: field larger")


@pytest.mark.parametrize(
    "out, match",
    [
        ("", "an empty file name"),
        ("{tmp}", "is a directory"),
        ("{tmp}/no/such/d.csv", "does not exist"),
        ("/proc/hds-pbd-test.csv", "cannot write"),
        ("/dev/null", "not a regular file"),
    ],
)
def test_learn_refuses_an_unwritable_out_before_work(capsys, rec, tmp_path, out, match):
    refused(capsys, "learn", rec, "--out", out.format(tmp=tmp_path), match=match)


def test_learn_refuses_devices_and_directories_as_input(capsys, tmp_path):
    refused(capsys, "learn", "/dev/zero", "--out", tmp_path / "d.csv", match="not a regular")
    refused(capsys, "learn", tmp_path, "--out", tmp_path / "d.csv", match="is a directory")


# --------------------------------------------------------------------------- plan, YAML


def test_plan_dev_zero_is_refused_in_bounded_memory():
    proc = run_limited("plan", "/dev/zero", mb=1024)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (
        "hds-pbd: error: /dev/zero: demonstrations file is not a regular file (a device or a pipe)"
    )


BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, c in zip("abcdefgh", "bcdefghi")
)


def test_a_yaml_alias_bomb_is_refused_in_bounded_memory(tmp_path):
    demos, _ = write_example(tmp_path)
    task = tmp_path / "bomb.yaml"
    label = "".join(f"      {line}\n" for line in BOMB.splitlines())
    task.write_text("task_dof: 2\nstart: A\ngoal: G\nstates:\n  - id: A\n    label:\n" + label)
    assert len(task.read_bytes()) < 600  # 10**9 strings once its aliases are expanded
    proc = run_limited("plan", demos, "--task", task, mb=1024)
    assert proc.returncode == 2, proc.stderr
    assert "expands to more than" in proc.stderr and len(proc.stderr.splitlines()) == 1


@pytest.mark.parametrize(
    "text, match",
    [
        ("[a, b]: 1\n", "a key must be a plain value"),
        ("task_dof: " + "[" * 1000 + "]" * 1000 + "\n", "nested deeper than 64 levels"),
        ("task_dof: 2\nstart: A\ntask_dof: 3\n", "task_dof: key repeated (first on line 1)"),
        ("task_dof: 2\nstates: {? [x]: 1}\n", "a key must be a plain value"),
    ],
)
def test_malformed_yaml_is_one_input_error(capsys, tmp_path, text, match):
    demos, _ = write_example(tmp_path)
    task = tmp_path / "bad.yaml"
    task.write_text(text)
    refused(capsys, "plan", demos, "--task", task, match=match)


def test_plan_checks_its_plot_before_work(capsys, tmp_path):
    demos, task = write_example(tmp_path)
    common = ["plan", demos, "--task", task, "--all-dispositions", "--plot"]
    refused(capsys, *common, "/proc/graph.png", match="cannot write")
    refused(capsys, *common, tmp_path / "no" / "g.png", match="does not exist")
    refused(capsys, *common, demos, match="must end in .png or .svg")
    refused(capsys, "plan", demos, "--task", task, "--plot", tmp_path / "g.png",
            match="draws the paths of --all-dispositions")  # fmt: skip
    old = tmp_path / "g.svg"
    old.write_text("<svg/>")
    refused(capsys, "plan", demos, "--task", tmp_path / "none.yaml", "--all-dispositions",
            "--plot", old, match="task file not found")  # fmt: skip
    assert old.read_text() == "<svg/>"


# --------------------------------------------------------------------------- noise, perturb


@pytest.mark.parametrize(
    "text, match",
    [
        ("force_std: 1.0e300\n", "force_std = 1e+300: must be in [0, 100] N"),
        ("pose_std: [0, 0, 7, 0]\n", "pose_std[2] = 7: must be in [0, 1] rad"),
        ("force_std: 1\nforce_std: 2\n", "key repeated"),
    ],
)
def test_monitor_noise_out_of_range(capsys, rec, tmp_path, text, match):
    noise = tmp_path / "noise.yaml"
    noise.write_text(text)
    refused(capsys, "monitor", rec, "--noise", noise, match=match)


@pytest.mark.parametrize(
    "text, match",
    [
        ("spring_scale: !Uniform {min: -1.0, max: -0.5}\n", "spring_scale.min = -1.0"),
        ("friction_scale: !Uniform {min: -0.5, max: 1.0}\n", "friction_scale.min = -0.5"),
        ("friction_scale: !Uniform {min: 1.0, max: 1e9}\n", "friction_scale.max = 1000000000.0"),
        ("support_offset_m: [1.0, 0.0]\n", "support_offset_m[0] = 1.0"),
        ("spring_scale: {uniform: [0.9, 1.1]}\n", "spring_scale: the {uniform: [lo, hi]} form"),
        ("force_std: 1.0e300\n", "force_std = 1e+300"),
    ],
)
def test_execute_refuses_perturbations_out_of_range_before_work(capsys, tmp_path, text, match):
    perturb = tmp_path / "p.yaml"
    perturb.write_text(text)
    t0 = time.monotonic()
    refused(capsys, "execute", "--perturb", perturb, "--quiet", match=match)
    assert time.monotonic() - t0 < 2  # refused before the learning and the simulation


@pytest.mark.parametrize(
    "more, match",
    [
        (["--seed", "-1"], "--seed = '-1': must be in [0, 4294967295]"),
        (["--log-dir", "/proc/hds-pbd-logs"], "--log-dir"),
        (["--meshcat-html", "/proc/replay.html"], "--meshcat-html"),
        (["--time-limit", "1e300"], "--time-limit = 1e+300: must be in"),
        (["--path", "2-99999-1"], "--path = '99999': not a state of the task"),
    ],
)
def test_execute_checks_options_and_outputs_before_work(capsys, more, match):
    t0 = time.monotonic()
    refused(capsys, "execute", "--quiet", *more, match=match)
    assert time.monotonic() - t0 < 5


def test_execute_refuses_a_recording_out_of_range(capsys, rec, recording_text):
    rec.write_text(_with_cell(recording_text, "fl_y", "1e300"))
    refused(capsys, "execute", "--demos", rec, "--quiet", match="fl_y = '1e300'")


def test_demonstrate_checks_its_out_and_seed_before_work(capsys, tmp_path):
    common = ["demonstrate", "--strategy", "head=guided,body=push-forward", "--quiet"]
    t0 = time.monotonic()
    refused(capsys, *common, "--out", "/proc/rec.csv", match="cannot write")
    refused(capsys, *common, "--out", tmp_path, match="is a directory")
    refused(capsys, *common, "--out", tmp_path / "r.csv", "--seed", "-1", match="--seed")
    assert time.monotonic() - t0 < 5


# --------------------------------------------------------------------------- experiment


def _experiment(tmp_path, out, *more, trial_fn="fake_trial", trials="2", workers="0"):
    demos, task = write_example(tmp_path)
    return [
        "experiment",
        "--out",
        out,
        "--demos",
        demos,
        "--task",
        task,
        "--dispositions",
        "time",
        "--trials",
        trials,
        "--workers",
        workers,
        "--trial-fn",
        f"tests.experiment_trials:{trial_fn}",
        "--no-progress",
        "--no-replays",
        *more,
    ]


@pytest.mark.parametrize(
    "more, match",
    [
        (["--trials", "1000000000"], "--trials = '1000000000': must be in [1, 10000]"),
        (["--workers", "100000"], "--workers = '100000': must be in [0, 256]"),
        (["--seed", "-1"], "--seed = '-1': must be in [0, 4294967295]"),
        (["--dask", "notanaddress"], "--dask = 'notanaddress': not a scheduler address"),
        (["--out", ""], "--out = '': an empty directory name"),
        (["--time-limit", "1e300"], "--time-limit = 1e+300: must be in [0.001, 3600] s"),
    ],
)
def test_experiment_refuses_unbounded_or_bad_options_at_once(capsys, tmp_path, more, match):
    t0 = time.monotonic()
    refused(capsys, *_experiment(tmp_path, tmp_path / "exp", *more), match=match)
    assert time.monotonic() - t0 < 5
    assert not (tmp_path / "exp" / "results.csv").exists()


@pytest.mark.parametrize(
    "name, content, match",
    [
        ("results.csv", None, "results file is a directory"),
        ("experiment.json", None, "settings file is a directory"),
        ("experiment.json", '{"seed": 0, "sce', "not a readable settings file"),
        ("experiment.json", "[1, 2]", "not a settings file"),
        ("results.csv", "a,b\n1,2\n", "not a results file (no column 'path_name')"),
    ],
)
def test_experiment_refuses_damaged_outputs(capsys, tmp_path, name, content, match):
    out = tmp_path / "exp"
    out.mkdir()
    if content is None:
        (out / name).mkdir()
    else:
        (out / name).write_text(content)
    refused(capsys, *_experiment(tmp_path, out), match=match)
    if content is not None:
        assert (out / name).read_text() == content  # left as it was


def test_damaged_parquet_is_refused_not_read_silently(capsys, tmp_path, rec):
    pytest.importorskip("pyarrow")
    from hds_pbd.experiment.runner import load_results
    from hds_pbd.recording import load_recording, make_recording, save_recording

    junk = tmp_path / "results.parquet"
    junk.write_bytes(b"PAR1" + b"\x00junk" * 50 + b"PAR1")
    with pytest.raises(ValueError, match="not a readable Parquet results file"):
        load_results(junk)
    refused(capsys, "monitor", junk, match="not a readable Parquet file")
    good = load_recording(rec)
    forces = good.forces.copy()
    forces[3, 1] = 1e300
    bad = make_recording(good.times, good.poses, forces, truth=good.truth)
    save_recording(bad, tmp_path / "bad.parquet")
    refused(capsys, "learn", tmp_path / "bad.parquet", "--out", tmp_path / "d.csv",
            match="fl_y = 1e+300: data row 4: must be in [-100000, 100000] N")  # fmt: skip


def test_a_junk_results_row_is_skipped_with_its_line_and_run_again(capsys, tmp_path):
    out = tmp_path / "exp"
    argv = _experiment(tmp_path, out)
    assert run(capsys, *argv)[0] == 0
    results = out / "results.csv"
    lines = results.read_text().splitlines()
    kept = [lines[0], lines[1], "junk,that is no row", *lines[3:]]
    results.write_text("\n".join(kept) + "\n")
    code, out_text, err = run(capsys, *argv)
    assert code == 0, err
    assert f"{results}:3: skipped a torn or unreadable row" in err
    assert "4 trials" in out_text  # time and copy, 2 each: the junk one ran again


def test_resume_does_not_depend_on_how_out_is_spelled_nor_on_a_move(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = _experiment(tmp_path, "exp", trials="1")
    k = argv.index("--demos")
    del argv[k : k + 2]  # the default: DIR/demos.csv (learned once; here already there)
    (tmp_path / "exp").mkdir()
    (tmp_path / "exp" / "demos.csv").write_text(DEMOS_CSV)
    assert run(capsys, *argv)[0] == 0
    argv[argv.index("--out") + 1] = str(tmp_path / "exp")
    code, _, err = run(capsys, *argv)
    assert code == 0, err
    (tmp_path / "moved").mkdir()
    os.rename(tmp_path / "exp", tmp_path / "moved" / "exp")
    monkeypatch.chdir(tmp_path / "moved")
    argv[argv.index("--out") + 1] = "exp"
    code, text, err = run(capsys, *argv)
    assert code == 0, err
    assert "(2 trials in exp/results.csv)" in text
    settings = json.loads(Path("exp/experiment.json").read_text())
    assert settings["demos"] == "demos.csv"  # stored relative to the directory


def test_a_second_run_on_one_out_is_refused_and_a_stale_lock_taken_over(capsys, tmp_path):
    out = tmp_path / "exp"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (out / ".lock").write_text(f"{holder.pid}\n")
        refused(capsys, *_experiment(tmp_path, out), match=f"another run (pid {holder.pid})")
    finally:
        holder.kill()
        holder.wait()
    code, _, err = run(capsys, *_experiment(tmp_path, out))
    assert code == 0, err
    assert not (out / ".lock").exists()


def test_infrastructure_failures_do_not_exit_0(capsys, tmp_path):
    code, out, err = run(
        capsys, *_experiment(tmp_path, tmp_path / "exp", trial_fn="dead_trial", workers="1")
    )
    assert code == 2
    assert err.strip().splitlines() == [
        f"hds-pbd: error: {tmp_path / 'exp' / 'results.csv'}: infra_failure = 4: 4 trials "
        "failed for an infrastructure reason (a worker or the cluster died); see the reason "
        "column, then run again to retry them"
    ]
    assert "wrote" in out  # the report is written all the same


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] not in "ZX":
                kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_killing_experiment_leaves_no_worker(tmp_path, sig):
    argv = _experiment(tmp_path, tmp_path / "exp", trial_fn="slow_trial", workers="2")
    env = {**os.environ, "DRAKE_ALLOW_NETWORK": "none", "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(
        [*HDS_PBD, *argv[0:]], cwd=REPO, env=env, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 30
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 3:  # 2 and the resource tracker
            time.sleep(0.2)
            workers = _children(proc.pid)
        assert len(workers) >= 3, "the workers did not start"
        proc.send_signal(sig)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)], "workers outlived the experiment"
        if sig != signal.SIGKILL:  # stopped as by Ctrl-C: the lock released
            assert proc.returncode == 130, proc.stderr.read()
            assert not (tmp_path / "exp" / ".lock").exists()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_trial_that_exits_is_a_failed_trial_not_a_dead_worker(capsys, tmp_path):
    code, _, err = run(
        capsys, *_experiment(tmp_path, tmp_path / "exp", trial_fn="exiting_trial", workers="1")
    )
    assert code == 0, err
    rows = pd.read_csv(tmp_path / "exp" / "results.csv")
    assert rows["error"].all() and not rows["infra_failure"].any()
    assert rows["reason"].str.startswith("error: SystemExit: Failure at prismatic_spring").all()


def test_a_full_disk_leaves_the_earlier_output_and_no_temporary(capsys, rec, tmp_path, monkeypatch):
    import errno

    out = tmp_path / "demos.csv"
    out.write_text(DEMOS_CSV)

    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    refused(capsys, "learn", rec, "--out", out, match="No space left on device")
    assert out.read_text() == DEMOS_CSV
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demos.csv", "r.csv"]
