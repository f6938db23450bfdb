"""Real-time factor of the closed-loop execution diagram, against the bare plant.

Both do the same contact-rich work in this one process, at a 1 ms step with hydroelastic
contact:

* ``execution``: :func:`~hds_pbd.execution.MakeExecutionDiagram` running a disposition's
  path from the start (Process Monitor, Event Path Planner, Discrete Event Controller,
  hybrid controller, sensors), for ``--duration`` simulated seconds. The arm's joint
  positions are sampled every 10 ms.
* ``bare plant``: the same plant under its own joint PD (SAP's implicit PD, gravity
  compensation) replaying those joint positions, so that it makes the same contacts; no
  Python system but the (unread) sensors.
* ``--split`` adds ``torque replay``: the execution's plant (no joint PD) driven open loop
  by the arm torques an untimed execution recorded at every step, a zero-order hold; it
  retraces the execution exactly (the largest joint deviation is printed). Its speed is
  the closed loop's physics without the Python systems: execution vs torque replay is the
  Python systems' cost, torque replay vs bare plant that of explicit vs implicit torques.

RTF = simulated s / wall s of ``Simulator.AdvanceTo``; best of ``--repeats`` (the variants
take turns in every repeat, so that a change of machine load hits both). The issue's
targets: execution RTF >= 1.0, and >= 0.60 of the bare plant's.

Usage: ``python scripts/bench_execution.py [--duration 8] [--repeats 2]
[--disposition time] [--render] [--split]`` (``--render`` also writes ``diagrams/execution.svg``).
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")

from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder, EventStatus  # noqa: E402
from pydrake.systems.primitives import TrajectorySource  # noqa: E402
from pydrake.trajectories import PiecewisePolynomial  # noqa: E402

from hds_pbd.execution import (  # noqa: E402
    MakeExecutionDiagram,
    learn_from_recordings,
    load_execution_config,
    make_planner,
)
from hds_pbd.plant import DIMENSIONS, MakeSpindlePlantDiagram, load_plant_scenario  # noqa: E402
from hds_pbd.plant.builders import ARM_INSTANCE  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STEP = 0.001  # the plant's time step, s


def run_execution(
    learned,
    disposition: str,
    duration: float,
    render: bool,
    controller_period: float,
) -> dict:
    config = load_execution_config(controller_period_s=controller_period)
    planner = make_planner(learned, disposition)
    diagram, h = MakeExecutionDiagram(config, planner, learned.commands)
    if render:
        from hds_pbd.render import RenderDiagram

        out = RenderDiagram(diagram, ROOT / "diagrams" / "execution.svg", max_depth=1)
        print(f"wrote {out.relative_to(ROOT)}")
    sim = Simulator(diagram)
    sim.Initialize()
    rc = h.robot.GetMyContextFromRoot(sim.get_context())
    mc = h.monitor.GetMyContextFromRoot(sim.get_context())
    state = h.robot.GetOutputPort("plant.scorbot_state")
    times, qs = [0.0], [np.array(state.Eval(rc))[:5]]
    wall = 0.0
    t = 0.0
    while t < duration - 1e-9:
        t = min(t + 0.01, duration)
        start = time.perf_counter()
        sim.AdvanceTo(t)
        wall += time.perf_counter() - start
        times.append(t)
        qs.append(np.array(state.Eval(rc))[:5])
    return {
        "rtf": duration / wall,
        "times": np.array(times),
        "q": np.array(qs).T,
        "formation": h.monitor.GetOutputPort("formation").Eval(mc),
        "compute": {
            "monitor": h.monitor.compute_time_s,
            "planner": h.planner.compute_time_s,
            "dec": h.dec.compute_time_s,
            "controller": h.robot.GetSubsystemByName("controller").compute_time_s,
        },
        "wall": wall,
    }


def record_execution(
    learned, disposition: str, duration: float, controller_period: float
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """The execution's arm torques and joint positions after every step (untimed).

    Returns
    -------
    dict
        Step index k -> (τ applied over step k, N·m, shape (5,); q at k·h, rad, shape (5,)).
        One ``AdvanceTo``: chunk ends off the event grid would add zero-length steps.
    """
    config = load_execution_config(controller_period_s=controller_period)
    diagram, h = MakeExecutionDiagram(config, make_planner(learned, disposition), learned.commands)
    sim = Simulator(diagram)
    mbp = h.robot.GetSubsystemByName("plant")
    arm = mbp.GetModelInstanceByName(ARM_INSTANCE)
    actuation = mbp.get_actuation_input_port(arm)
    steps: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def record(root) -> EventStatus:
        ctx = mbp.GetMyContextFromRoot(root)
        steps[round(root.get_time() / STEP)] = (
            np.array(actuation.Eval(ctx)),
            mbp.GetPositions(ctx, arm).copy(),
        )
        return EventStatus.Succeeded()

    sim.set_monitor(record)
    sim.Initialize()
    sim.AdvanceTo(duration)
    return steps


def run_bare(times: np.ndarray, q: np.ndarray, duration: float) -> dict:
    scenario = dc.replace(
        load_plant_scenario("scorbot_weld"), initial_pose=list(DIMENSIONS.start_pose)
    )
    builder = DiagramBuilder()
    plant = builder.AddSystem(MakeSpindlePlantDiagram(scenario))
    traj = PiecewisePolynomial.FirstOrderHold(times, q)
    source = builder.AddSystem(TrajectorySource(traj, output_derivative_order=1))
    builder.Connect(source.get_output_port(), plant.GetInputPort("plant.desired_state"))
    sim = Simulator(builder.Build())
    sim.Initialize()
    start = time.perf_counter()
    sim.AdvanceTo(duration)
    return {"rtf": duration / (time.perf_counter() - start)}


def run_torque_replay(steps: dict[int, tuple[np.ndarray, np.ndarray]], duration: float) -> dict:
    """The execution's plant (no joint PD, no gravity compensation) driven open loop by the
    execution's recorded arm torques (a zero-order hold at the step): the physics of the
    closed loop without any Python system but the (unread) sensors."""
    from hds_pbd.control.diagram import torque_controlled

    scenario = torque_controlled(
        dc.replace(load_plant_scenario("scorbot_weld"), initial_pose=list(DIMENSIONS.start_pose))
    )
    builder = DiagramBuilder()
    plant = builder.AddSystem(MakeSpindlePlantDiagram(scenario))
    ks = sorted(steps)
    # Breaks half a step early, so that the plant's update at k·h reads step k's torque
    # whichever way k·h rounds; the last value is held.
    times = np.append(np.array(ks) * STEP - 0.5 * STEP, ks[-1] * STEP + 1.0)
    values = np.array([steps[k][0] for k in ks] + [steps[ks[-1]][0]]).T
    times[0] = 0.0
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, values)))
    builder.Connect(source.get_output_port(), plant.GetInputPort("plant.actuation"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.Initialize()
    mbp = plant.GetSubsystemByName("plant")
    arm = mbp.GetModelInstanceByName(ARM_INSTANCE)
    pc = mbp.GetMyContextFromRoot(sim.get_context())
    wall, drift = 0.0, 0.0
    for k in range(10, ks[-1] + 1, 10):
        start = time.perf_counter()
        sim.AdvanceTo(k * STEP)
        wall += time.perf_counter() - start
        drift = max(drift, float(np.max(np.abs(mbp.GetPositions(pc, arm) - steps[k][1]))))
    return {"rtf": duration / wall, "drift": drift}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs per variant (best kept)")
    parser.add_argument("--disposition", default="time", help="whose path is executed")
    parser.add_argument("--render", action="store_true", help="write diagrams/execution.svg")
    parser.add_argument(
        "--controller-period", type=float, default=0.001, help="hybrid controller period, s"
    )
    parser.add_argument(
        "--split",
        action="store_true",
        help="also replay the execution's joint torques open loop into the bare plant",
    )
    args = parser.parse_args()
    learned = learn_from_recordings()
    runs: dict[str, list[dict]] = {"execution": [], "bare": [], "torque": []}
    if args.split:
        rec = record_execution(learned, args.disposition, args.duration, args.controller_period)
    for k in range(max(1, args.repeats)):
        ex = run_execution(
            learned,
            args.disposition,
            args.duration,
            args.render and k == 0,
            args.controller_period,
        )
        runs["execution"].append(ex)
        runs["bare"].append(run_bare(ex["times"], ex["q"], args.duration))
        if args.split:
            runs["torque"].append(run_torque_replay(rec, args.duration))
    ex = max(runs["execution"], key=lambda r: r["rtf"])
    bare = max(runs["bare"], key=lambda r: r["rtf"])
    print(
        f"Execution of the {args.disposition} path, {args.duration:g} s simulated from the "
        f"start (reached formation {ex['formation']}), 1 ms step, hydroelastic, controller "
        f"every {args.controller_period * 1e3:g} ms, best of {max(1, args.repeats)}"
    )
    print(f"{'variant':<44} {'RTF':>6} {'ratio':>6}")
    print(f"{'bare plant (joint PD replaying the same motion)':<44} {bare['rtf']:6.2f} {1:6.2f}")
    print(f"{'execution diagram (HDS loop)':<44} {ex['rtf']:6.2f} {ex['rtf'] / bare['rtf']:6.2f}")
    if args.split:
        tq = max(runs["torque"], key=lambda r: r["rtf"])
        label = "bare plant, the execution's torques open loop"
        print(f"{label:<44} {tq['rtf']:6.2f} {tq['rtf'] / bare['rtf']:6.2f}")
        print(
            f"  (torque replay's largest joint deviation from the execution: {tq['drift']:.2e} rad)"
        )
    share = ", ".join(f"{k} {v / ex['wall']:.0%}" for k, v in ex["compute"].items())
    print(f"share of the execution's wall time: {share}")
    print("targets: execution RTF >= 1.0; ratio >= 0.60")


if __name__ == "__main__":
    main()
