"""The CLI's surface: help that states every default, one time-limit default for execute and
experiment."""

from __future__ import annotations

import argparse
import json

import pytest

from hds_pbd.cli import HelpFormatter, _build_parser, main
from hds_pbd.execution import load_scenario
from hds_pbd.limits import DEFAULT_TIME_LIMIT_S
from tests.helpers import write_example

PARSER = _build_parser()
SUBCOMMANDS = next(a for a in PARSER._actions if isinstance(a, argparse._SubParsersAction)).choices


def _help_of(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    return HelpFormatter(parser.prog)._expand_help(action)


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_option_has_help_that_states_its_default(name):
    parser = SUBCOMMANDS[name]
    assert parser.formatter_class is HelpFormatter
    missing = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        text = _help_of(parser, action) if action.help else ""
        flag = "/".join(action.option_strings) or action.dest
        if not text.strip():
            missing.append(f"{flag}: no help")
        elif not (
            isinstance(action, argparse._StoreTrueAction | argparse._StoreConstAction)
            or not action.option_strings
            or "(default" in text
            or "default:" in text
            or action.required
        ):
            missing.append(f"{flag}: no default stated ({text!r})")
    assert not missing, missing


def test_a_default_is_shown_once(capsys):
    with pytest.raises(SystemExit):
        PARSER.parse_args(["experiment", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert (
        "(default: 10, as seed 001)" in text and "(default: 10, as seed 001) (default" not in text
    )


def test_execute_and_experiment_share_one_time_limit(tmp_path, capsys):
    assert DEFAULT_TIME_LIMIT_S == 60.0
    assert load_scenario("default").run.time_limit_s == DEFAULT_TIME_LIMIT_S
    assert load_scenario("paper").run.time_limit_s == DEFAULT_TIME_LIMIT_S
    demos, task = write_example(tmp_path)
    argv = ["experiment", "--out", str(tmp_path / "exp"), "--demos", demos, "--task", task,
            "--dispositions", "time", "--trials", "1", "--workers", "0", "--no-progress",
            "--no-replays", "--trial-fn", "tests.experiment_trials:fake_trial"]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    settings = json.loads((tmp_path / "exp" / "experiment.json").read_text())
    assert settings["time_limit"] == DEFAULT_TIME_LIMIT_S


def test_counts_agree_with_their_nouns_and_floats_print_rounded():
    from hds_pbd.fmt import dumps, plural, rounded

    assert plural(1, "trial") == "1 trial" and plural(0, "path") == "0 paths"
    assert rounded({"t": [13.499999999999757, 0.1 + 0.2], "n": 3}) == {"t": [13.5, 0.3], "n": 3}
    assert dumps({"x": 2.675000000000001}, indent=None) == '{"x": 2.675}'


def test_learn_and_experiment_print_one_thing_in_the_singular(tmp_path, capsys):
    from hds_pbd.demonstrator import default_demonstrations_dir

    rec = default_demonstrations_dir() / "demo2.csv"
    assert main(["learn", str(rec), "--out", str(tmp_path / "d.csv"), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)["demonstrations"][0]
    assert len(repr(row["duration_s"])) <= 14 and len(repr(row["length_m"])) <= 14
    assert main(["learn", str(rec), "--out", str(tmp_path / "d.csv")]) == 0
    assert "(1 demonstration)" in capsys.readouterr().out
    demos, task = write_example(tmp_path)
    argv = ["experiment", "--out", str(tmp_path / "exp"), "--demos", demos, "--task", task,
            "--dispositions", "time", "--no-copy", "--trials", "1", "--workers", "0",
            "--no-progress", "--no-replays",
            "--trial-fn", "tests.experiment_trials:fake_trial"]  # fmt: skip
    assert main(argv) == 0
    assert "(1 trial in " in capsys.readouterr().out
    report = (tmp_path / "exp" / "report.md").read_text()
    assert "1 trial over 1 path (1 counted, 0 infrastructure failures left out)" in report
    assert "1 trial per path on this process" in report
