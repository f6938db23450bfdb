"""``hds-pbd monitor``: run a Process Monitor over a recorded time series and score it.

``hds-pbd monitor RECORDING.csv [--task DIR] [--monitor geometric|learned] [--noise FILE]
[--json]`` prints the recognised state path (consecutive repeats merged) and its events; where the
recording has a ``truth`` column, also the per-sample accuracy, the confusion table, the
median event-detection delay and the missed and spurious event counts.

The noise file is YAML::

    pose_std: [0.0005, 0.0005, 0.0087, 0.0005]   # x m, y m, theta rad, delta m
    force_std: 0.2                                 # N, every force component

Either key may be left out: the monitor then assumes its default for it.

With ``--task DIR`` (a directory that ``hds-pbd task build`` made) the recording is of that
task (its header names the task and its load cells) and the task's monitor reads it: the
learned one that ``hds-pbd task train-monitor DIR`` trained where the directory holds it
(the default there), else the geometric one (``--monitor learned`` is then refused);
without ``--noise`` it expects the noise the recording's header states.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import yaml

from hds_pbd.cli.options import nonnegative_number
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS, run_monitor
from hds_pbd.errors import InputError
from hds_pbd.fmt import dumps
from hds_pbd.limits import check_range
from hds_pbd.metrics import (
    DEFAULT_WINDOW_S,
    Event,
    accuracy,
    confusion_table,
    events,
    match_events,
    state_path,
)
from hds_pbd.recording import Recording, load_recording
from hds_pbd.safeio import compose_yaml, load_yaml, read_text

NOISE_KEYS = ("pose_std", "force_std")


def add_monitor_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``monitor`` subcommand to an ``add_subparsers()`` object.

    Parameters
    ----------
    subparsers
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser, with ``run`` defaulting to :func:`run_monitor_command`.
    """
    parser = subparsers.add_parser(
        "monitor",
        help="recognise the contact states of a recorded time series",
        description=(
            "Run a Process Monitor over a recording (columns t,x,y,theta,delta,fl_x,fl_y,"
            "fr_x,fr_y[,truth]; another task's: f_<cell>_x,f_<cell>_y per load cell) and "
            "print the recognised state path, each event stamped at the first of the samples "
            "that confirmed it; with a truth column, also the accuracy, the confusion table "
            "and the events' delays from the truth's."
        ),
    )
    parser.add_argument("recording", metavar="RECORDING.csv", help="the recorded time series")
    parser.add_argument(
        "--task",
        metavar="DIR",
        help="a task directory that hds-pbd task build made, whose recording this is "
        "(default: the bundled spindle)",
    )
    parser.add_argument(
        "--monitor",
        default=None,
        choices=list(MONITOR_KINDS),
        help=f"the monitor algorithm (default: {DEFAULT_MONITOR}; with --task DIR, the "
        "learned monitor hds-pbd task train-monitor DIR trained, else geometric)",
    )
    parser.add_argument(
        "--noise",
        metavar="FILE",
        help="YAML with pose_std: [x, y, theta, delta] (m, m, rad, m) and force_std (N) "
        "(default: the noise the recording's header states, else the monitor's)",
    )
    parser.add_argument(
        "--window",
        type=str,
        default=str(DEFAULT_WINDOW_S),
        metavar="S",
        help=f"event matching window, s (default: {DEFAULT_WINDOW_S:g})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run_monitor_command)
    return parser


def _window(text: Any) -> float:
    return check_range(nonnegative_number(text, "--window"), "window", field="--window")


def _nonnegative(value: Any, *, source: str, line: int, field: str, quantity: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError("not a number", source=source, line=line, field=field, value=value)
    if not (math.isfinite(value) and value >= 0):
        raise InputError(
            "must be finite and >= 0", source=source, line=line, field=field, value=value
        )
    return check_range(value, quantity, source=source, line=line, field=field)


def load_noise(path: str) -> dict[str, Any]:
    """Load and check a sensor-noise YAML file.

    Parameters
    ----------
    path
        YAML mapping with ``pose_std`` (4 standard deviations: x m, y m, theta rad,
        delta m), ``force_std`` (one standard deviation, N), or both; all finite and >= 0.
        A key left out is left to the monitor's default.

    Returns
    -------
    dict
        ``{"pose_std": [4 floats], "force_std": float}``, with the keys the file has.

    Raises
    ------
    InputError
        On a missing, empty, binary or broken file, no key or an unknown key, or a value of
        the wrong kind, naming the file, the line, the key and the value.
    """
    text = read_text(path, "noise file")
    node = compose_yaml(text, path)
    data = load_yaml(text, path)
    if not isinstance(data, dict) or not isinstance(node, yaml.MappingNode):
        raise InputError(
            "a noise file must be a mapping with pose_std and/or force_std", source=path, line=1
        )
    lines: dict[Any, int] = {}
    items: dict[Any, yaml.Node] = {}
    for key_node, value_node in node.value:
        lines[key_node.value] = key_node.start_mark.line + 1
        items[key_node.value] = value_node
    for key in data:
        if key not in NOISE_KEYS:
            raise InputError(
                f"unknown key (expected {', '.join(NOISE_KEYS)})",
                source=path,
                line=lines.get(str(key)),
                field=str(key),
            )
    if not data:
        raise InputError("a noise file needs pose_std, force_std or both", source=path, line=1)
    noise: dict[str, Any] = {}
    if "pose_std" in data:
        pose = data["pose_std"]
        pose_line = lines["pose_std"]
        if not isinstance(pose, list) or len(pose) != 4:
            raise InputError(
                "must be a list of 4 standard deviations [x, y, theta, delta] (m, m, rad, m)",
                source=path,
                line=pose_line,
                field="pose_std",
                value=pose,
            )
        children = getattr(items["pose_std"], "value", [])
        noise["pose_std"] = [
            _nonnegative(
                v,
                source=path,
                line=children[k].start_mark.line + 1 if k < len(children) else pose_line,
                field=f"pose_std[{k}]",
                quantity="pose_std_angle" if k == 2 else "pose_std_position",
            )
            for k, v in enumerate(pose)
        ]
    if "force_std" in data:
        noise["force_std"] = _nonnegative(
            data["force_std"],
            source=path,
            line=lines["force_std"],
            field="force_std",
            quantity="force_std",
        )
    return noise


def _make_monitor(kind: str, noise: dict[str, Any] | None) -> Any:
    from hds_pbd.contact.monitors import make_monitor  # written alongside; imported late

    return make_monitor(kind, noise)


def monitor_report(
    recording: Recording, recognised: list[str], window_s: float = DEFAULT_WINDOW_S
) -> dict[str, Any]:
    """Everything ``hds-pbd monitor --json`` prints, from the recognised labels.

    Parameters
    ----------
    recording
        The recording the monitor ran over.
    recognised
        The recognised formation at each sample; length ``len(recording)``.
    window_s
        Event matching window, s.

    Returns
    -------
    dict
        ``path``, ``events`` (``[{"t", "from", "to"}]``), ``samples``, ``has_truth``, and
        ``accuracy``, ``correct_samples``, ``confusion`` (``{truth: {recognised: count}}``),
        ``delays_s`` (per true event, ``None`` when missed), ``delay_median_s``,
        ``true_events``, ``missed``, ``spurious`` (counts), all ``None`` without truth.
    """
    found = events(recording.times, recognised)
    out: dict[str, Any] = {
        "recording": recording.source,
        "samples": len(recording),
        "path": state_path(recognised),
        "events": [_event_json(e) for e in found],
        "has_truth": recording.truth is not None,
        "accuracy": None,
        "correct_samples": None,
        "confusion": None,
        "delays_s": None,
        "delay_median_s": None,
        "window_s": window_s,
        "true_events": None,
        "missed": None,
        "spurious": None,
    }
    if recording.truth is None:
        return out
    truth = recording.truth
    match = match_events(events(recording.times, truth), found, window_s)
    table = confusion_table(truth, recognised)
    out.update(
        accuracy=accuracy(truth, recognised),
        correct_samples=sum(a == b for a, b in zip(truth, recognised)),
        confusion={
            str(row): {str(col): int(table.loc[row, col]) for col in table.columns}
            for row in table.index
        },
        delays_s=list(match.delays_s),
        delay_median_s=match.median_delay_s,
        true_events=len(match.true_events),
        missed=len(match.missed),
        spurious=len(match.spurious),
    )
    return out


def _event_json(e: Event) -> dict[str, Any]:
    return {"t": e.t, "from": e.source, "to": e.target}


def format_report(report: dict[str, Any], monitor: str) -> str:
    """The readable text of :func:`monitor_report`'s result."""
    lines = [
        f"recording  {report['recording']} ({report['samples']} samples; monitor {monitor})",
        f"path       {' -> '.join(report['path'])}",
        f"events     {len(report['events'])} (each at the onset of its evidence)",
    ]
    if report["events"]:
        width = max(len(e["from"]) for e in report["events"])
        for e in report["events"]:
            lines.append(f"  {e['t']:>10.4f} s  {e['from']:>{width}} -> {e['to']}")
    if not report["has_truth"]:
        lines.append("truth      none (no truth column): no accuracy or delay")
        return "\n".join(lines)
    n = report["samples"]
    acc = report["accuracy"]
    median = report["delay_median_s"]
    median_text = "-" if median is None else f"{median:.4f} s"
    detected = report["true_events"] - report["missed"]
    lines += [
        f"accuracy   {acc:.4f} ({report['correct_samples']}/{n} samples)",
        f"delay      median {median_text} over {detected} of {report['true_events']} true "
        f"events (window {report['window_s']:g} s)",
        f"missed     {report['missed']}",
        f"spurious   {report['spurious']}",
        "confusion  (rows: truth, columns: recognised, samples)",
    ]
    table = report["confusion"]
    cols = list(dict.fromkeys(c for row in table.values() for c in row))
    head_w = max([len("truth")] + [len(r) for r in table])
    widths = [max(len(c), *(len(str(row.get(c, 0))) for row in table.values())) for c in cols]
    lines.append(
        "  " + "truth".ljust(head_w) + "  " + "  ".join(c.rjust(w) for c, w in zip(cols, widths))
    )
    for row_label, row in table.items():
        cells = "  ".join(str(row.get(c, 0)).rjust(w) for c, w in zip(cols, widths))
        lines.append("  " + row_label.ljust(head_w) + "  " + cells)
    return "\n".join(lines)


def run_monitor_command(args: argparse.Namespace) -> str:
    """Run ``hds-pbd monitor``; returns the text to print.

    Parameters
    ----------
    args
        ``recording`` (path), ``monitor`` (``"geometric"`` or ``"learned"``), ``noise``
        (path or ``None``), ``json`` (bool), and optionally ``window`` (s).

    Raises
    ------
    InputError
        On a bad recording, noise file, monitor kind or window.
    """
    from hds_pbd.contact.task_contact import (
        check_recording_task,
        load_task_contact,
        make_task_monitor,
        monitor_kind,
    )

    task_dir = getattr(args, "task", None)
    contact = None if task_dir is None else load_task_contact(task_dir)
    kind = monitor_kind(getattr(args, "monitor", None), contact)
    if kind not in MONITOR_KINDS:
        raise InputError(
            f"unknown monitor (expected one of {', '.join(MONITOR_KINDS)})",
            field="--monitor",
            value=kind,
        )
    window_s = _window(getattr(args, "window", DEFAULT_WINDOW_S))
    recording = load_recording(args.recording)
    check_recording_task(recording, contact)
    noise_path = getattr(args, "noise", None)
    noise = load_noise(noise_path) if noise_path else None
    if contact is None:
        monitor = _make_monitor(kind, noise)
    else:
        expected = noise if noise is not None else recording.header.get("noise")
        monitor = make_task_monitor(kind, expected, contact)
    recognised = [
        str(s) for s in run_monitor(monitor, recording.times, recording.poses, recording.forces)
    ]
    report = monitor_report(recording, recognised, window_s)
    if getattr(args, "json", False):
        report["monitor"] = kind
        report["noise"] = noise
        return dumps(report)
    return format_report(report, kind)
