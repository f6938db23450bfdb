"""Demonstrate the spindle insertion, or any built task, yourself in Meshcat, and record it.

Usage::

    python scripts/teleoperate.py --out build/teleop.csv              # keyboard
    python scripts/teleoperate.py --out build/teleop.csv --gamepad
    python scripts/teleoperate.py --out build/teleop.csv --script session.yaml
    python scripts/teleoperate.py --out build/peg.csv --task build/peg  # a built task

Open the printed URL. Keyboard: arrows or WASD move the part (1 mm a press, held keys
repeat), Q / E turn it, = / - change the step, Enter finishes (see ``hds_pbd.teleop``).
Gamepad: left stick moves, right stick turns, D-pad and bumpers nudge, Start finishes
(press a button in the Meshcat window first so that the browser sees the gamepad). The
session also ends 1 s after the part is seated, or at ``--time-limit``. The recording has
the format of ``hds-pbd demonstrate`` (read it with ``hds-pbd monitor REC.csv``); with
``--task DIR`` (a directory ``hds-pbd task build`` wrote), that of ``hds-pbd demonstrate
--task DIR`` (read it with ``hds-pbd monitor REC.csv --task DIR``, ``hds-pbd learn REC.csv
--task DIR``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hds_pbd.errors import InputError

if TYPE_CHECKING:
    from hds_pbd.demonstration.task_setting import TaskSetting
    from hds_pbd.plant.config import PlantScenario


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be finite and > 0: {text!r}")
    return value


def _nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be finite and >= 0: {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="teleoperate.py",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n".join(__doc__.splitlines()[2:]),
    )
    device = parser.add_mutually_exclusive_group()
    device.add_argument("--gamepad", action="store_true", help="drive with a gamepad")
    device.add_argument("--script", metavar="FILE.yaml", help="scripted input (see hds_pbd.teleop)")
    parser.add_argument("--out", required=True, metavar="REC.csv", help="the recording")
    parser.add_argument(
        "--time-limit", type=_positive, default=300.0, metavar="S", help="longest session, s"
    )
    parser.add_argument(
        "--seated-hold",
        type=_nonnegative,
        default=1.0,
        metavar="S",
        help="end once seated this long, s (0: never end on seating; default 1)",
    )
    parser.add_argument(
        "--scenario",
        default="free_spindle",
        help="a key of the bundled plant.yaml",
    )
    parser.add_argument(
        "--task",
        metavar="DIR",
        help="a task directory that hds-pbd task build made: its free part at its start "
        "pose, sensor noise, load cells and goal (default: the bundled spindle)",
    )
    parser.add_argument("--seed", type=int, default=0, metavar="N", help="sensor noise seed")
    parser.add_argument(
        "--realtime", action="store_true", help="pace a scripted session to the wall clock"
    )
    parser.add_argument("--no-meshcat", action="store_true", help="no viewer (scripts only)")
    parser.add_argument(
        "--no-wait", action="store_true", help="start without waiting for a browser"
    )
    parser.add_argument("--html", metavar="FILE.html", help="also save the session as a page")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    out = Path(args.out)
    try:
        if not out.parent.is_dir():
            raise InputError("directory does not exist", field="--out", value=str(out))
        if args.no_meshcat and not args.script:
            raise InputError("a person needs the viewer: --no-meshcat is for --script only")
        if args.html and args.no_meshcat:
            raise InputError("--html needs the viewer", field="--html", value=args.html)
        return _run(args, out)
    except InputError as e:
        print(f"teleoperate.py: error: {e}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace, out: Path) -> int:
    from hds_pbd.execution import meshcat_allowed
    from hds_pbd.plant import load_plant_scenario
    from hds_pbd.recording import save_recording
    from hds_pbd.teleop import (
        MeshcatGamepad,
        MeshcatKeyboard,
        load_teleop_script,
        run_teleop,
        session_text,
    )

    try:
        scenario = load_plant_scenario(args.scenario)
    except (RuntimeError, ValueError) as e:
        raise InputError(str(e).splitlines()[0], field="--scenario", value=args.scenario) from None
    scenario.sensors.seed = args.seed
    setting = _task(args.task) if args.task is not None else None
    script = load_teleop_script(args.script) if args.script else None

    meshcat = None
    if not args.no_meshcat:
        from pydrake.geometry import StartMeshcat

        # Meshcat is a web server on localhost, live until the session ends, which
        # DRAKE_ALLOW_NETWORK=none refuses: say so rather than lift the setting.
        if not meshcat_allowed():
            raise InputError(
                "the teleoperation page needs Drake's Meshcat server on localhost; run with "
                "DRAKE_ALLOW_NETWORK=meshcat (or --no-meshcat)",
                field="DRAKE_ALLOW_NETWORK",
            )
        meshcat = StartMeshcat()
        meshcat.SetCameraPose(*_camera(setting, scenario))
        print(f"Meshcat: {meshcat.web_url()}", flush=True)

    if script is not None:
        device = script
    elif args.gamepad:
        device = MeshcatGamepad(meshcat)
        print(
            "gamepad: left stick moves, right stick turns, D-pad / bumpers nudge, Start "
            "finishes (press a button in the Meshcat window first)",
            flush=True,
        )
    else:
        device = MeshcatKeyboard(meshcat)
        print(
            "keyboard (click into the Meshcat window first): arrows / WASD move, Q / E turn, "
            "= / - step size, Enter finishes",
            flush=True,
        )
    if device.interactive and not args.no_wait:
        print("waiting for a browser to connect (Ctrl-C to stop) ...", flush=True)
        try:
            while meshcat.GetNumActiveConnections() == 0:
                time.sleep(0.1)
        except KeyboardInterrupt:
            return 1
        time.sleep(1.0)  # let the browser load the scene
    if args.html:
        meshcat.StartRecording(set_visualizations_while_recording=True)

    def progress(text: str) -> None:
        print(f"teleoperate.py: {text}", file=sys.stderr, flush=True)

    session = run_teleop(
        device,
        scenario=scenario,
        meshcat=meshcat,
        time_limit=args.time_limit,
        realtime=True if args.realtime else None,
        seated_hold=args.seated_hold if args.seated_hold > 0 else None,
        progress=progress if device.interactive else None,
        task=setting,
    )
    try:
        save_recording(session.recording, out)
    except OSError as e:
        raise InputError(f"cannot write: {e.strerror}", field="--out", value=str(out)) from None
    if args.html:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        Path(args.html).write_text(meshcat.StaticHtml(), encoding="utf-8")
    print(session_text(session, out))
    if args.html:
        print(f"wrote {args.html}")
    return 0


def _task(directory: str) -> TaskSetting:
    """The built task of ``--task``; an error names the option when not its file."""
    from hds_pbd.demonstration.task_setting import load_task_setting

    try:
        return load_task_setting(directory)
    except InputError as e:
        if e.source == directory and e.field is None:
            raise InputError(e.message, source=directory, field="--task") from None
        raise


def _camera(setting: TaskSetting | None, scenario: PlantScenario) -> tuple[list, list]:
    """Meshcat's camera position and target, m: in front of the task (−y of its frame),
    looking down at the middle of the set-point's workspace box."""
    if setting is None:
        return [0.0, -0.42, 0.55], [0.0, -0.02, 0.10]
    from hds_pbd.teleop import task_limits

    w = task_limits(setting.contact.geometry.task, scenario.hand.kp).workspace
    size = max(w[1] - w[0], w[3] - w[2])
    centre = np.array([(w[0] + w[1]) / 2, (w[2] + w[3]) / 2])
    model = setting.plant
    c, s = math.cos(model.yaw), math.sin(model.yaw)
    turn = np.array([[c, -s], [s, c]])
    target = np.asarray(model.origin) + turn @ centre
    eye = target + turn @ np.array([0.0, -1.3 * size])
    z = model.plane_height
    return [*map(float, eye), z + 1.5 * size], [*map(float, target), z]


if __name__ == "__main__":
    sys.exit(main())
