"""``hds-pbd monitor`` with a fake monitor: text, JSON, noise files and refusals."""

import argparse
import json
import sys
import types

import pytest

from hds_pbd.cli.monitor import add_monitor_parser, load_noise, run_monitor_command
from hds_pbd.contact.monitor_api import MonitorState
from hds_pbd.errors import InputError

HEADER = "t,x,y,theta,delta,fl_x,fl_y,fr_x,fr_y"
# x picks the fake monitor's formation: < 0.1 -> 2, < 0.2 -> 21, else 27.
XS = [0.0, 0.0, 0.0, 0.15, 0.15, 0.15, 0.15, 0.25, 0.15, 0.25]
TRUTH = ["2", "2", "21", "21", "21", "21", "27", "27", "27", "8"]


class FakeMonitor:
    """Thresholds on x, no hysteresis: a monitor whose every output is known."""

    name = "fake"

    def initial_state(self) -> MonitorState:
        return MonitorState(current="2")

    def step(self, state, t, pose, forces):
        label = "2" if pose[0] < 0.1 else "21" if pose[0] < 0.2 else "27"
        if label == state.current:
            return state
        return MonitorState(current=label, since=t)


@pytest.fixture
def made(monkeypatch):
    """Replaces hds_pbd.contact.monitors with a fake; returns the calls to make_monitor."""
    calls = []

    def make_monitor(kind, noise):
        calls.append((kind, noise))
        return FakeMonitor()

    module = types.ModuleType("hds_pbd.contact.monitors")
    module.make_monitor = make_monitor
    monkeypatch.setitem(sys.modules, "hds_pbd.contact.monitors", module)
    return calls


def write_recording(tmp_path, truth=True, name="rec.csv"):
    lines = [HEADER + (",truth" if truth else "")]
    for k, x in enumerate(XS):
        row = f"{k * 0.01:.2f},{x},0,0,0,0,0,0,0"
        lines.append(row + (f",{TRUTH[k]}" if truth else ""))
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def parse(*argv):
    parser = argparse.ArgumentParser(prog="hds-pbd")
    sub = parser.add_subparsers(dest="command")
    monitor = add_monitor_parser(sub)
    assert monitor.prog == "hds-pbd monitor"
    return parser.parse_args(["monitor", *argv])


def test_parser_defaults():
    args = parse("r.csv")
    assert args.run is run_monitor_command
    # No --monitor: the learned one for the spindle, the geometric one with --task DIR.
    assert (args.recording, args.monitor, args.noise, args.json, args.task) == (
        "r.csv",
        None,
        None,
        False,
        None,
    )
    from hds_pbd.contact.task_contact import monitor_kind

    assert monitor_kind(args.monitor, None) == "learned"
    assert parse("r.csv", "--monitor", "learned", "--json").monitor == "learned"
    with pytest.raises(SystemExit):
        parse("r.csv", "--monitor", "psychic")


def test_json_with_truth(tmp_path, made, capsys):
    args = parse(write_recording(tmp_path), "--json")
    out = json.loads(args.run(args))
    assert capsys.readouterr() == ("", "")
    assert made == [("learned", None)]
    assert out["path"] == ["2", "21", "27", "21", "27"]
    assert [(e["from"], e["to"]) for e in out["events"]] == [
        ("2", "21"),
        ("21", "27"),
        ("27", "21"),
        ("21", "27"),
    ]
    assert [e["t"] for e in out["events"]] == pytest.approx([0.03, 0.07, 0.08, 0.09])
    assert out["accuracy"] == 0.6 and out["correct_samples"] == 6 and out["samples"] == 10
    assert out["confusion"] == {
        "2": {"2": 2, "21": 0, "27": 0},
        "21": {"2": 1, "21": 3, "27": 0},
        "27": {"2": 0, "21": 2, "27": 1},
        "8": {"2": 0, "21": 0, "27": 1},
    }
    assert out["delay_median_s"] == pytest.approx(0.01)
    assert out["delays_s"][:2] == pytest.approx([0.01, 0.01]) and out["delays_s"][2] is None
    assert (out["true_events"], out["missed"], out["spurious"]) == (3, 1, 2)
    assert out["monitor"] == "learned" and out["noise"] is None and out["window_s"] == 0.5


def test_json_without_truth(tmp_path, made):
    args = parse(write_recording(tmp_path, truth=False), "--json", "--monitor", "learned")
    out = json.loads(run_monitor_command(args))
    assert made == [("learned", None)]
    assert out["path"] == ["2", "21", "27", "21", "27"] and len(out["events"]) == 4
    for key in ("accuracy", "delay_median_s", "confusion", "missed", "spurious", "delays_s"):
        assert out[key] is None


def test_text_with_truth(tmp_path, made):
    path = write_recording(tmp_path)
    text = run_monitor_command(parse(path))
    assert text.splitlines() == [
        f"recording  {path} (10 samples; monitor learned)",
        "path       2 -> 21 -> 27 -> 21 -> 27",
        "events     4 (each at the onset of its evidence)",
        "      0.0300 s   2 -> 21",
        "      0.0700 s  21 -> 27",
        "      0.0800 s  27 -> 21",
        "      0.0900 s  21 -> 27",
        "accuracy   0.6000 (6/10 samples)",
        "delay      median 0.0100 s over 2 of 3 true events (window 0.5 s)",
        "missed     1",
        "spurious   2",
        "confusion  (rows: truth, columns: recognised, samples)",
        "  truth  2  21  27",
        "  2      2   0   0",
        "  21     1   3   0",
        "  27     0   2   1",
        "  8      0   0   1",
    ]


def test_text_without_truth_and_a_narrow_window(tmp_path, made):
    text = run_monitor_command(parse(write_recording(tmp_path, truth=False)))
    assert text.splitlines()[-1] == "truth      none (no truth column): no accuracy or delay"
    out = json.loads(
        run_monitor_command(parse(write_recording(tmp_path), "--json", "--window", "0.005"))
    )
    assert out["delay_median_s"] is None and out["missed"] == 3 and out["spurious"] == 4


def test_noise_file_is_checked_and_passed_on(tmp_path, made):
    noise = tmp_path / "noise.yaml"
    noise.write_text("pose_std: [0.0005, 0.0005, 0.0087, 0]\nforce_std: 0.2\n")
    args = parse(write_recording(tmp_path), "--noise", str(noise), "--json")
    out = json.loads(run_monitor_command(args))
    expected = {"pose_std": [0.0005, 0.0005, 0.0087, 0.0], "force_std": 0.2}
    assert made == [("learned", expected)] and out["noise"] == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("force_std: 0.5\n", {"force_std": 0.5}),
        ("pose_std: [0.001, 0.002, 0.5, 0.004]\n", {"pose_std": [0.001, 0.002, 0.5, 0.004]}),
    ],
)
def test_noise_keys_left_out_are_left_to_the_monitor(tmp_path, text, expected):
    path = tmp_path / "noise.yaml"
    path.write_text(text)
    assert load_noise(str(path)) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{}\n", ":1: a noise file needs pose_std, force_std or both"),
        (
            "pose_std: [0, 0, 0, 0]\nforce_std: 1\nforce_mean: 0\n",
            ":3: force_mean: unknown key (expected pose_std, force_std)",
        ),
        (
            "pose_std: [0, 0, 0]\nforce_std: 1\n",
            ":1: pose_std = [0, 0, 0]: must be a list of 4 standard deviations "
            "[x, y, theta, delta] (m, m, rad, m)",
        ),
        (
            "force_std: 1\npose_std:\n  - 0\n  - 0\n  - -0.5\n  - 0\n",
            ":5: pose_std[2] = -0.5: must be finite and >= 0",
        ),
        ("pose_std: [0, 0, .nan, 0]\nforce_std: 1\n", ":1: pose_std[2] = nan: must be finite"),
        ("pose_std: [0, 0, 0, 0]\nforce_std: lots\n", ":2: force_std = 'lots': not a number"),
        ("pose_std: [0, 0, 0, 0]\nforce_std: true\n", ":2: force_std = True: not a number"),
        ("pose_std: [0, 0, 0, 0]\nforce_std: [1\n", ":3: broken YAML"),
        ("- 1\n- 2\n", ":1: a noise file must be a mapping with pose_std and/or force_std"),
    ],
)
def test_bad_noise_files(tmp_path, text, message):
    path = tmp_path / "noise.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_noise(str(path))
    assert str(info.value).startswith(str(path) + message)


def test_missing_noise_file(tmp_path, made):
    missing = str(tmp_path / "none.yaml")
    with pytest.raises(InputError) as info:
        run_monitor_command(parse(write_recording(tmp_path), "--noise", missing))
    assert str(info.value) == f"{missing}: noise file not found"
    assert made == []


def test_bad_recording_is_refused_before_the_monitor_is_made(tmp_path, made):
    path = tmp_path / "bad.csv"
    path.write_text(f"{HEADER}\n0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,nan\n")
    with pytest.raises(InputError) as info:
        run_monitor_command(parse(str(path)))
    assert str(info.value) == f"{path}:3: fr_y = 'nan': must be finite"
    assert made == []


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"monitor": "psychic"}, "--monitor = 'psychic': unknown monitor (expected one of "),
        ({"window": "soon"}, "--window = 'soon': not a number"),
        ({"window": "-1"}, "--window = '-1': must be finite and >= 0"),
    ],
)
def test_bad_options_from_a_namespace(tmp_path, made, changes, message):
    values = {"recording": write_recording(tmp_path), "monitor": "geometric", "noise": None}
    values.update(json=False, **changes)
    with pytest.raises(InputError) as info:
        run_monitor_command(argparse.Namespace(**values))
    assert str(info.value).startswith(message)


def test_namespace_without_optional_fields(tmp_path, made):
    args = argparse.Namespace(recording=write_recording(tmp_path))
    assert run_monitor_command(args).splitlines()[1] == "path       2 -> 21 -> 27 -> 21 -> 27"
