"""The simulated human demonstrator: strategy parsing, one short simulated demonstration,
and the shipped default set of six demonstrations.

Signatures (decided from the task geometry, in contact primitives so that they do not hang
on formation ids; see ``hds_pbd.demonstrator.strategy_signature``), with "head in" meaning a
head vertex (a, d) on the left rebate's floor or back wall (edges 4, 5; a head vertex on the
rebate's front wall alone, ``a-3``, only hooks over the lip):

- direct-head: no right-support contact before the head is in;
- guided: the spindle's back side rests on the right support's front-inner corner G
  (``G-cd``) before the head is in;
- delayed: the tail touches the right rebate (b or c on edges 11-13) before the head is in;
- push-forward: after the head is in, the tail face meets the right rebate's back corner I
  (``I-bc``);
- creep-over: after the head is in, the tail face meets the right lip corner H (``H-bc``);
- direct-body: after the head is in, nothing touches a side of the right rebate (its front
  and back walls, edges 11 and 13, or corners H and I) before seated; contacts on corner G
  and the lip's inner face left over from guiding (e.g. ``G-bc+a-4+c-10+d-5``) do not count.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.cli.demonstrate import add_demonstrate_parser, run_demonstrate_command
from hds_pbd.demonstrator import (
    BODY_STRATEGIES,
    HEAD_STRATEGIES,
    Guarded,
    Hold,
    Move,
    Strategy,
    Style,
    _expand,
    default_demonstrations_dir,
    draw_style,
    load_default_demonstrations,
    parse_strategy,
    relabel,
    strategy_signature,
    truth_signature,
)
from hds_pbd.errors import InputError
from hds_pbd.metrics import state_path
from hds_pbd.recording import load_recording

ROOT = Path(__file__).resolve().parents[1]


# --- parsing ------------------------------------------------------------------------------
def test_parse_strategy_both_orders_and_spaces():
    assert parse_strategy("head=guided,body=push-forward") == Strategy("guided", "push-forward")
    assert parse_strategy(" body = creep-over , head = direct-head ") == Strategy(
        "direct-head", "creep-over"
    )
    assert parse_strategy("head=delayed,body=direct-body").text() == (
        "head=delayed,body=direct-body"
    )


@pytest.mark.parametrize(
    "text, needle",
    [
        ("", "empty strategy"),
        ("head=guided", "missing body=NAME"),
        ("body=creep-over", "missing head=NAME"),
        ("head=sideways,body=creep-over", "unknown head strategy 'sideways' (known: direct-head"),
        ("head=guided,body=jump", "unknown body strategy 'jump' (known: push-forward"),
        ("head=guided,body=creep-over,head=guided", "head given twice"),
        ("hand=guided,body=creep-over", "unknown key 'hand'"),
        ("head:guided,body=creep-over", "expected head=NAME,body=NAME"),
        ("head=delayed,body=creep-over", "combines with body=direct-body only"),
    ],
)
def test_parse_strategy_errors(text, needle):
    with pytest.raises(InputError) as err:
        parse_strategy(text)
    assert needle in str(err.value)
    assert "--strategy" in str(err.value)


def test_cli_parser_and_bad_input(tmp_path):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    add_demonstrate_parser(sub)
    args = parser.parse_args(
        ["demonstrate", "--strategy", "head=guided,body=jump", "--out", str(tmp_path / "r.csv")]
    )
    with pytest.raises(InputError, match="unknown body strategy"):
        args.run(args)
    for flag, value, needle in (
        ("--seed", "x", "not an integer"),
        ("--seed", "-1", r"must be in \[0, 4294967295\]"),
        ("--rate", "300", "whole divisor"),
    ):
        args = parser.parse_args(
            [
                "demonstrate",
                "--strategy",
                "head=guided,body=direct-body",
                "--out",
                str(tmp_path / "r.csv"),
                flag,
                value,
            ]
        )
        with pytest.raises(InputError, match=needle):
            run_demonstrate_command(args)
    args = parser.parse_args(
        ["demonstrate", "--strategy", "head=guided,body=direct-body", "--out", "/no/such/r.csv"]
    )
    with pytest.raises(InputError, match="directory /no/such does not exist"):
        run_demonstrate_command(args)
    # A sketch instead of a strategy: one of the two, and a sketch of the spindle task.
    with pytest.raises(SystemExit):
        parser.parse_args(
            ["demonstrate", "--strategy", "head=guided,body=direct-body", "--waypoints", "w.yaml"]
            + ["--out", str(tmp_path / "r.csv")]
        )
    peg = ROOT / "models/peg_in_hole/demonstrations/straight-in.yaml"
    args = parser.parse_args(
        ["demonstrate", "--waypoints", str(peg), "--out", str(tmp_path / "r.csv")]
    )
    with pytest.raises(InputError, match="task 'peg_in_hole'"):
        run_demonstrate_command(args)
    args = parser.parse_args(
        ["demonstrate", "--waypoints", "no.yaml", "--out", str(tmp_path / "r.csv")]
    )
    with pytest.raises(InputError, match="no.yaml"):
        run_demonstrate_command(args)


# --- style --------------------------------------------------------------------------------
def test_style_is_seeded_and_varies():
    assert draw_style(7, 12) == draw_style(7, 12)
    speeds = {round(draw_style(s, 12).speed, 6) for s in range(20)}
    assert len(speeds) == 20
    assert all(0.8 <= v <= 1.25 for v in speeds)
    assert any(any(draw_style(s, 12).retries) for s in range(5))


def test_expand_inserts_hesitation_and_retry():
    g = Guarded((-0.04, 0.0, 0.0), side="left", force=1.0, retry=True)
    plan = [Move((0.0, 0.0, 0.0), 1.0), g]
    style = Style(hesitations=(0.3, 0.0), retries=(False, True), backoff=0.005)
    out = _expand(plan, style)
    assert isinstance(out[0], Hold) and out[0].duration == 0.3
    assert out[2] == g
    back = out[3]
    assert isinstance(back, Move) and back.relative
    np.testing.assert_allclose(back.target, (0.005, 0.0, 0.0))
    assert out[5] == Guarded((-0.04, 0.0, 0.0), side="left", force=1.0, retry=False)
    assert len(out) == 6


# --- signatures ---------------------------------------------------------------------------
def test_signature_rules():
    no = ()
    guided = [no, ("G-cd",), ("G-cd", "a-4", "d-5"), ("a-4", "d-4"), ("a-4", "b-12")]
    assert strategy_signature([*guided[:-1], ("I-bc", "a-3", "d-4"), ("seated",)]) == (
        "guided",
        "push-forward",
    )
    assert strategy_signature([no, ("d-5",), ("a-4", "d-5"), ("H-bc", "a-4"), ("s",)]) == (
        "direct-head",
        "creep-over",
    )
    assert strategy_signature([no, ("d-5",), ("a-4", "d-4"), ("s",)]) == (
        "direct-head",
        "direct-body",
    )
    assert strategy_signature([no, ("A-da",), ("B-da",), ("b-12",), no, ("a-4", "d-4")]) == (
        "delayed",
        "direct-body",
    )
    # Leaving corner G after guiding is not a body contact; touching the rebate's wall is.
    assert strategy_signature([*guided[:3], ("G-bc", "a-4", "c-10", "d-5"), ("s",)]) == (
        "guided",
        "direct-body",
    )
    assert strategy_signature([*guided[:3], ("a-4", "b-11"), ("s",)]) == ("guided", "?")
    # Hooking the head over the left lip (a-3) while the tail reaches the floor is delayed.
    assert strategy_signature(
        [no, ("A-da",), ("B-da",), ("B-ab", "a-3"), ("b-12",), ("B-ab", "a-4"), ("s",)]
    ) == ("delayed", "direct-body")
    # The head never reaches the rebate: no strategy shown.
    assert strategy_signature([no, ("A-da",), no]) == ("?", "?")


# --- one simulated demonstration ----------------------------------------------------------
@pytest.fixture(scope="module")
def short_demo(tmp_path_factory):
    """head=direct-head,body=direct-body, seed 2 (the default set's demo2), through the
    subcommand, written and read back."""
    path = tmp_path_factory.mktemp("demo") / "rec.csv"
    parser = argparse.ArgumentParser()
    add_demonstrate_parser(parser.add_subparsers())
    args = parser.parse_args(
        [
            "demonstrate",
            "--strategy",
            "head=direct-head,body=direct-body",
            "--seed",
            "2",
            "--out",
            str(path),
            "--quiet",
        ]
    )
    text = args.run(args)
    return text, load_recording(path)


def test_short_demonstration_reaches_seated(short_demo):
    text, rec = short_demo
    assert "seated yes" in text
    assert rec.truth[-1] == "1"
    assert rec.header["seated"] is True
    assert rec.header["strategy"] == "head=direct-head,body=direct-body"
    assert rec.header["seed"] == 2
    assert truth_signature(rec) == ("direct-head", "direct-body")
    # Seated pose: both ends on the rebate floors, δ ≈ 5 mm (sensed, with noise).
    from hds_pbd.plant.dimensions import DIMENSIONS

    np.testing.assert_allclose(rec.poses[-40:].mean(0), DIMENSIONS.goal_pose, atol=2e-3)


def test_short_demonstration_columns_and_rates(short_demo):
    _, rec = short_demo
    for name in ("vx", "vy", "vtheta", "vdelta", "hand_fx", "hand_fy", "hand_tz", "segment"):
        assert name in rec.extra_columns
    np.testing.assert_allclose(np.diff(rec.times), 0.005, atol=1e-9)
    h = rec.header
    assert h["task"] == "spindle" and h["record_period_s"] == 0.005
    assert h["noise"]["force_std"] == 0.05
    assert h["dimensions"]["support_gap_m"] == 0.24
    # The velocities integrate to the sensed (noisy, σ 0.5 mm) position.
    for v_col, k in (("vx", 0), ("vy", 1), ("vdelta", 3)):
        v = rec.frame[v_col].astype(float).to_numpy()
        steps = 0.5 * (v[1:] + v[:-1]) * np.diff(rec.times)
        integral = rec.poses[0, k] + np.concatenate([[0.0], np.cumsum(steps)])
        assert np.median(np.abs(integral - rec.poses[:, k])) < 2e-3, v_col
    # The hand pushed toward the left support while compressing the spindle.
    fx = rec.frame["hand_fx"].astype(float).to_numpy()
    assert fx.min() < -3.0
    # The left support carried the compression load.
    assert rec.forces[:, 0].min() < -3.0


def test_demonstration_is_reproducible_and_matches_the_shipped_one(short_demo):
    _, rec = short_demo
    shipped = load_recording(default_demonstrations_dir() / "demo2.csv")
    assert shipped.header["strategy"] == rec.header["strategy"]
    np.testing.assert_array_equal(rec.times, shipped.times)
    np.testing.assert_array_equal(rec.poses, shipped.poses)
    np.testing.assert_array_equal(rec.forces, shipped.forces)
    assert rec.truth == shipped.truth
    assert {k: v for k, v in rec.header.items() if k != "wall_s"} == {
        k: v for k, v in shipped.header.items() if k != "wall_s"
    }


# --- the shipped default set --------------------------------------------------------------
def _default_set():
    d = default_demonstrations_dir()
    index = json.loads((d / "index.json").read_text())
    return [(e, load_recording(d / e["file"])) for e in index]


def test_default_set_covers_every_strategy():
    recs = _default_set()
    assert len(recs) == 6
    assert [r for _, r in recs] == load_default_demonstrations()
    heads = {parse_strategy(r.header["strategy"]).head for _, r in recs}
    bodies = {parse_strategy(r.header["strategy"]).body for _, r in recs}
    assert heads == set(HEAD_STRATEGIES)
    assert bodies == set(BODY_STRATEGIES)
    total = sum((default_demonstrations_dir() / e["file"]).stat().st_size for e, _ in recs)
    assert total < 5e6


@pytest.mark.parametrize("k", range(6))
def test_default_demonstration_seated_with_signature(k):
    entry, rec = _default_set()[k]
    want = parse_strategy(rec.header["strategy"])
    assert entry["strategy"] == rec.header["strategy"]
    assert rec.truth[-1] == "1", state_path(rec.truth)
    assert truth_signature(rec) == (want.head, want.body), state_path(rec.truth)
    assert len(state_path(rec.truth)) >= 3


def test_default_set_truth_is_the_labellers():
    """The shipped truth is today's labelling of the recorded true poses; when the catalogue
    or the labeller changes, run ``scripts/make_default_demonstrations.py --relabel --out
    hds_pbd/data/demonstrations``."""
    for _, rec in _default_set():
        fresh = relabel(rec)
        assert fresh.truth == rec.truth, (
            f"{rec.source}: stale truth; run scripts/make_default_demonstrations.py --relabel "
            "--out hds_pbd/data/demonstrations"
        )
        assert fresh == rec


def test_relabel_needs_the_true_pose():
    _, rec = _default_set()[0]
    from hds_pbd.recording import make_recording

    bare = make_recording(rec.times, rec.poses, rec.forces, truth=rec.truth)
    with pytest.raises(InputError, match="truth_x"):
        relabel(bare)


def test_default_set_truth_labels_match_the_catalogue():
    """The header's formation labels are the shipped catalogue's (ids are stable)."""
    from hds_pbd.contact.formations import load_spindle_catalogue

    cat = load_spindle_catalogue()
    for _, rec in _default_set():
        for fid, label in rec.header["truth_formations"].items():
            assert cat.by_id(fid).label == label


# --- scripts (no simulation) --------------------------------------------------------------
def _script(name: str, *args: str) -> str:
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = subprocess.run(
        [sys.executable, str(root / "scripts" / name), *args],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "DRAKE_ALLOW_NETWORK": "none"},
        check=False,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_scripts_report_and_relabel_saved_recordings(tmp_path):
    import shutil

    src = default_demonstrations_dir()
    for k, name in enumerate(("demo1.csv", "demo4.csv")):
        shutil.copy(src / name, tmp_path / f"demo_{k:03d}.csv")
    text = _script("bench_demonstrations.py", "--from", str(tmp_path))
    assert "head=guided,body=push-forward" in text and "success 1/1" in text
    assert "head=delayed,body=direct-body" in text
    assert "all: success 2/2" in text
    # How the geometric monitor's paths differ from the truth's: it adds visits to both.
    assert "of the 2 that differ, 0 only leave out visits of the truth and 2 show" in text

    copy = tmp_path / "set"
    shutil.copytree(src, copy)
    text = _script("make_default_demonstrations.py", "--relabel", "--out", str(copy))
    assert text.count("seated yes") == 6
    for name in ("demo1.csv", "demo6.csv"):
        assert (copy / name).read_text() == (src / name).read_text()
