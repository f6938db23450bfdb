"""The experiment report: its files exist, and its tables say what the results file says."""

import re

import numpy as np
import pandas as pd
import pytest

from hds_pbd.experiment.report import PAPER_TABLE_2, PathStory, paper_row, write_report
from hds_pbd.experiment.runner import load_results, run_trials
from tests.experiment_trials import dying_trial, specs

NAMES = ("time", "reliability", "copy")


def _log_dir(path, with_replay=True):
    path.mkdir(parents=True)
    t = np.linspace(0.0, 6.0, 61)
    formation = ["2"] * 20 + ["21"] * 20 + ["27"] * 15 + ["1"] * 6
    pd.DataFrame(
        {
            "t": t,
            "formation": formation,
            **{c: np.zeros_like(t) for c in ("x", "y", "theta")},
            **{c: np.sin(t + k) for k, c in enumerate(("fl_x", "fl_y", "fr_x", "fr_y"))},
        }
    ).to_csv(path / "timeline.csv", index=False)
    pd.DataFrame(
        {"time": [2.0, 4.0, 5.5], "from": ["2", "21", "27"], "to": ["21", "27", "1"], "label": "x"}
    ).to_csv(path / "events.csv", index=False)
    if with_replay:
        (path / "replay.html").write_text("<html><body>meshcat</body></html>\n")
    return path


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    out = tmp / "out"
    out.mkdir()
    results = run_trials(
        dying_trial,
        specs(names=NAMES, n=6, die_on=[5]),
        out / "results.csv",
        workers=2,
        progress=False,
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp / "graph.png")
    plt.close(fig)
    (tmp / "diagram.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"/>\n')
    logs = {
        "time": _log_dir(tmp / "logs" / "time"),
        "copy": _log_dir(tmp / "logs" / "copy", with_replay=False),
    }
    md = write_report(
        results,
        out,
        paths={"time": "2-5-1", "reliability": "2-21-1", "copy": "2-21-27-1"},
        graph_png=tmp / "graph.png",
        diagram_svg=tmp / "diagram.svg",
        trial_logs=logs,
        stories=[
            PathStory("time", "2-5-1", "direct-head", "push-forward", "over 2-21-1: Ct +5"),
            PathStory("copy", "2-21-27-1", "guided", "?", "the most frequent demonstration"),
        ],
    )
    return out, md


def _table(md_text, heading):
    """The first Markdown table after ``heading``: header and rows of cells."""
    section = md_text.split(heading, 1)[1]
    block = []
    for ln in section.splitlines()[1:]:
        if ln.startswith("|"):
            block.append(ln)
        elif block:
            break
    assert block, heading
    cells = [[c.strip() for c in ln.strip("|").split(" | ")] for ln in block]
    return cells[0], cells[2:]


def test_the_report_writes_its_files_and_every_file_it_links(report):
    out, md = report
    assert md == out / "report.md"
    for name in (
        "report.md",
        "report.html",
        "summary.csv",
        "success_rate.png",
        "execution_time.png",
        "graph_a.png",
        "diagram.svg",
        "timelines/time.png",
        "timelines/copy.png",
        "replays/time.html",
    ):
        assert (out / name).is_file(), name
    assert not (out / "replays" / "copy.html").exists()
    text = md.read_text()
    for target in re.findall(r"\]\(([^)]+)\)", text):
        assert (out / target).is_file(), target
    html = (out / "report.html").read_text()
    separators = re.findall(r"^\|(?::---|---:)\|", text, flags=re.M)
    assert html.count("<table>") == len(separators) >= 4
    for target in re.findall(r'(?:src|href)="([^"]+)"', html):
        assert (out / target).is_file(), target
    assert "Meshcat replay" in text and 'href="replays/time.html"' in html


def test_the_per_path_table_matches_the_results_file(report):
    out, md = report
    raw = pd.read_csv(out / "results.csv")
    header, rows = _table(md.read_text(), "## Per path")
    col = {h: k for k, h in enumerate(header)}
    assert [r[0] for r in rows] == list(NAMES)
    for r in rows:
        mine = raw[raw["path_name"] == r[0]]
        counted = mine[~mine["infra_failure"]]
        ok = counted[counted["success"]]
        assert int(r[col["n"]]) == len(counted) == 5
        assert int(r[col["successes"]]) == len(ok)
        assert float(r[col["success rate"]]) == pytest.approx(len(ok) / len(counted), abs=5e-4)
        assert int(r[col["infra failures"]]) == 1  # trial 5's worker died twice
        mean = r[col["exec time, successful (s)"]].split(" ± ")[0]
        assert float(mean) == pytest.approx(ok["execution_time"].mean(), abs=5e-3)
        compute = r[col["compute (s)"]].split(" ± ")[0]
        assert float(compute) == pytest.approx(counted["compute_time"].mean(), abs=5e-4)
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["successes"]) == [int(r[col["successes"]]) for r in rows]
    assert load_results(out / "results.csv").shape[0] == 18


def test_the_comparison_table_puts_seed_001s_rows_beside(report):
    _, md = report
    header, rows = _table(md.read_text(), "## Beside seed 001's Table 2")
    by_name = {r[0]: r for r in rows}
    time_row = by_name["time"]
    assert time_row[1] == "W_t"
    assert time_row[-5:] == ["2-5-75-6-7-8-54-47-1", "8", "6/10", "34.3", "1.04"]
    assert by_name["reliability"][-3] == "10/10"
    assert by_name["copy"][1] == "-" and by_name["copy"][-1] == "-"
    assert len(header) == len(time_row)


def test_paper_table_2_is_the_one_in_the_spec():
    assert [(r.weight, r.events, r.successes, r.exec_time) for r in PAPER_TABLE_2] == [
        ("W_t", 8, 6, 34.3),
        ("W_r, W_n", 10, 10, 52.7),
        ("W_e", 5, 7, 39.1),
        ("equal", 8, 8, 42.0),
    ]
    # The events column as printed: the W_e path has 6 transitions where it says 5.
    assert [len(r.path.split("-")) - 1 for r in PAPER_TABLE_2] == [8, 10, 6, 8]
    assert paper_row("demonstrations").path == paper_row("reliability").path
    assert paper_row("copy") is None


def test_the_pattern_section_checks_the_summary(report):
    from hds_pbd.experiment.pattern import pattern_checks

    out, md = report
    header, rows = _table(md.read_text(), "## Seed 001's pattern")
    assert header == ["claim", "seed 001", "this run", "verdict"]
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False, na_values=[""])
    summary["path"] = summary["path"].fillna("")
    expected = pattern_checks(summary)
    assert [r[0] for r in rows] == [c.claim for c in expected]
    assert [r[3] for r in rows] == [c.verdict for c in expected]
    # The fake trials report one path for time and reliability, so the claims between them
    # are not tested; those against copying are; no effort path ran.
    verdicts = dict(zip((c.claim for c in expected), (c.verdict for c in expected)))
    assert verdicts["the time path is the fastest"] == "not tested"
    assert verdicts["the effort path has the fewest events"] == "not tested"
    assert verdicts["the reliability path seats at least as often as copying"] != "not tested"
    assert verdicts["the time path is at least as fast as copying"] != "not tested"


def test_the_story_section_names_each_paths_strategies_and_outcome(report):
    out, md = report
    text = md.read_text()
    header, rows = _table(text, "## Each path: its strategies, why it was selected, its outcome")
    assert header == [
        "path name", "path", "head", "body", "selected because", "seated", "exec time (s)"
    ]  # fmt: skip
    summary = pd.read_csv(out / "summary.csv").set_index("path_name")
    (time_row, copy_row) = rows
    assert time_row[:5] == ["time", "2-5-1", "direct-head", "push-forward", "over 2-21-1: Ct +5"]
    assert time_row[5] == f"{summary.loc['time', 'successes']}/{summary.loc['time', 'n']}"
    assert copy_row[2:4] == ["guided", "?"]


def test_another_tasks_report_has_no_seed_001_sections(tmp_path):
    results = run_trials(
        dying_trial, specs(names=("time",), n=3, die_on=[]), tmp_path / "r.csv", workers=0
    )
    md = write_report(
        results,
        tmp_path / "out",
        paths={"time": "2-1"},
        paper_table=(),
        title="Monte Carlo trials of the peg_in_hole task per disposition",
    )
    text = md.read_text()
    assert text.startswith("# Monte Carlo trials of the peg_in_hole task per disposition")
    assert "Seed 001's pattern" not in text and "Table 2" not in text
    assert "## Per path" in text
