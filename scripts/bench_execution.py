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
* ``--split`` adds ``input replay``: the execution's plant (its actuator gains, no gravity
  compensation) driven open loop by the arm inputs an untimed execution recorded at every
  step (torques and, when the controller wires it, the PD's desired state), zero-order
  holds; it retraces the execution exactly (the largest joint deviation is printed). Its
  speed is the closed loop's physics without the Python systems: execution vs input replay
  is the Python systems' cost, input replay vs bare plant that of the arm's actuation.

RTF = simulated s / wall s of ``Simulator.AdvanceTo``; best of ``--repeats`` (the variants
take turns in every repeat, so that a change of machine load hits both). The execution and
the bare plant of each repeat run back to back, so their ratio per repeat is also printed,
with its median: on a shared machine whose speed drifts by ±20 % between runs it is the
steadier figure. RTFcpu is the same
with the process's CPU time, steadier than wall time on a loaded machine. The issue's
targets: execution RTF >= 1.0, and >= 0.60 of the bare plant's.

Usage: ``python scripts/bench_execution.py [--duration 8] [--repeats 2] [--split]
[--disposition time] [--render] [--compare-period 0.001] [--compare-localiser]
[--compare-scenario imperfect]`` (``--render`` also writes ``build/execution.svg``;
``--compare-period`` adds the execution with the controller at another period,
``--compare-localiser`` the execution without the support localiser,
``--compare-scenario`` the execution of another execution scenario, e.g. ``imperfect``
(the imperfect robot's plant), in the same run, taking turns with the default's in every
repeat, its ratio to the default's per repeat printed too).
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
    load_scenario,
    make_planner,
)
from hds_pbd.plant import DIMENSIONS, MakeSpindlePlantDiagram, load_plant_scenario  # noqa: E402
from hds_pbd.plant.builders import ARM_INSTANCE  # noqa: E402

STEP = 0.001  # the plant's time step, s


def run_execution(
    learned,
    disposition: str,
    duration: float,
    render: bool,
    controller_period: float,
    localise: bool = True,
    scenario: str = "default",
) -> dict:
    chosen = load_scenario(scenario, controller_period_s=controller_period, localise=localise)
    planner = make_planner(learned, disposition)
    diagram, h = MakeExecutionDiagram(chosen, planner, learned.commands, contact_gaps=learned.gaps)
    if render:
        from hds_pbd.render import RenderDiagram

        out = RenderDiagram(diagram, Path("build") / "execution.svg", max_depth=1)
        print(f"wrote {out}")
    sim = Simulator(diagram)
    sim.Initialize()
    rc = h.robot.GetMyContextFromRoot(sim.get_context())
    mc = h.monitor.GetMyContextFromRoot(sim.get_context())
    state = h.robot.GetOutputPort("plant.scorbot_state")
    times, qs = [0.0], [np.array(state.Eval(rc))[:5]]
    wall = cpu = 0.0
    t = 0.0
    while t < duration - 1e-9:
        t = min(t + 0.01, duration)
        start, start_cpu = time.perf_counter(), time.process_time()
        sim.AdvanceTo(t)
        wall += time.perf_counter() - start
        cpu += time.process_time() - start_cpu
        times.append(t)
        qs.append(np.array(state.Eval(rc))[:5])
    return {
        "rtf": duration / wall,
        "rtf_cpu": duration / cpu,
        "times": np.array(times),
        "q": np.array(qs).T,
        "formation": h.monitor.GetOutputPort("formation").Eval(mc),
        "compute": {
            "monitor": h.monitor.compute_time_s,
            "planner": h.planner.compute_time_s,
            "dec": h.dec.compute_time_s,
            "controller": h.robot.GetSubsystemByName("controller").compute_time_s,
            **({"localiser": h.localiser.compute_time_s} if h.localiser is not None else {}),
        },
        "wall": wall,
    }


def record_execution(learned, disposition: str, duration: float, controller_period: float) -> dict:
    """The execution's arm inputs and joint positions after every step (untimed).

    Returns
    -------
    dict
        ``steps``: step index k -> (τ on the actuation input over step k, N·m, (5,); the
        desired state over step k, (10,), or None when unwired; q at k·h, rad, (5,)).
        ``kd``: the arm actuators' PD damping, N·m·s/rad (zeros: pure torque actuators).
        One ``AdvanceTo``: chunk ends off the event grid would add zero-length steps.
    """
    scenario = load_scenario(controller_period_s=controller_period)
    diagram, h = MakeExecutionDiagram(
        scenario, make_planner(learned, disposition), learned.commands, contact_gaps=learned.gaps
    )
    sim = Simulator(diagram)
    mbp = h.robot.GetSubsystemByName("plant")
    arm = mbp.GetModelInstanceByName(ARM_INSTANCE)
    actuation = mbp.get_actuation_input_port(arm)
    desired = mbp.get_desired_state_input_port(arm)
    actuators = [mbp.get_joint_actuator(i) for i in mbp.GetJointActuatorIndices(arm)]
    kd = np.array([a.get_controller_gains().d if a.has_controller() else 0.0 for a in actuators])
    steps: dict[int, tuple] = {}

    def record(root) -> EventStatus:
        ctx = mbp.GetMyContextFromRoot(root)
        steps[round(root.get_time() / STEP)] = (
            np.array(actuation.Eval(ctx)),
            np.array(desired.Eval(ctx)) if desired.HasValue(ctx) else None,
            mbp.GetPositions(ctx, arm).copy(),
        )
        return EventStatus.Succeeded()

    sim.set_monitor(record)
    sim.Initialize()
    sim.AdvanceTo(duration)
    return {"steps": steps, "kd": kd}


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
    start, start_cpu = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    return {
        "rtf": duration / (time.perf_counter() - start),
        "rtf_cpu": duration / (time.process_time() - start_cpu),
    }


def _held(ks: list[int], values: list[np.ndarray]) -> TrajectorySource:
    """A zero-order hold of step k's value over step k. Breaks half a step early, so that the
    plant's update at k·h reads step k's value whichever way k·h rounds; the last is held."""
    times = np.append(np.array(ks) * STEP - 0.5 * STEP, ks[-1] * STEP + 1.0)
    times[0] = 0.0
    data = np.array([*values, values[-1]]).T
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, data))


def run_torque_replay(record: dict, duration: float) -> dict:
    """The execution's plant (gravity compensation off, the execution's actuator gains)
    driven open loop by the execution's recorded arm inputs (torques and, when wired, the
    PD's desired state): the physics of the closed loop without any Python system but the
    (unread) sensors."""
    from hds_pbd.station.hybrid_control import intersample_damped, torque_controlled

    base = dc.replace(load_plant_scenario("scorbot_weld"), initial_pose=list(DIMENSIONS.start_pose))
    steps, kd = record["steps"], record["kd"]
    ks = sorted(steps)
    wired = steps[ks[0]][1] is not None
    scenario = intersample_damped(base, kd) if wired else torque_controlled(base)
    builder = DiagramBuilder()
    plant = builder.AddSystem(MakeSpindlePlantDiagram(scenario))
    torques = builder.AddSystem(_held(ks, [steps[k][0] for k in ks]))
    builder.Connect(torques.get_output_port(), plant.GetInputPort("plant.actuation"))
    if wired:
        desired = builder.AddSystem(_held(ks, [steps[k][1] for k in ks]))
        builder.Connect(desired.get_output_port(), plant.GetInputPort("plant.desired_state"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.Initialize()
    mbp = plant.GetSubsystemByName("plant")
    arm = mbp.GetModelInstanceByName(ARM_INSTANCE)
    pc = mbp.GetMyContextFromRoot(sim.get_context())
    wall = cpu = drift = 0.0
    for k in range(10, ks[-1] + 1, 10):
        start, start_cpu = time.perf_counter(), time.process_time()
        sim.AdvanceTo(k * STEP)
        wall += time.perf_counter() - start
        cpu += time.process_time() - start_cpu
        drift = max(drift, float(np.max(np.abs(mbp.GetPositions(pc, arm) - steps[k][2]))))
    return {"rtf": duration / wall, "rtf_cpu": duration / cpu, "drift": drift}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs per variant (best kept)")
    parser.add_argument("--disposition", default="time", help="whose path is executed")
    parser.add_argument("--render", action="store_true", help="write build/execution.svg")
    parser.add_argument(
        "--controller-period",
        type=float,
        default=load_scenario().periods.controller_period_s,
        help="hybrid controller period, s (default the execution scenario's)",
    )
    parser.add_argument(
        "--split",
        action="store_true",
        help="also replay the execution's arm inputs open loop into its plant",
    )
    parser.add_argument(
        "--compare-period",
        type=float,
        default=None,
        help="also run the execution with the controller at this period, s (e.g. 0.001)",
    )
    parser.add_argument(
        "--compare-localiser",
        action="store_true",
        help="also run the execution without the support localiser",
    )
    parser.add_argument(
        "--compare-scenario",
        default=None,
        help="also run the execution of this execution scenario (e.g. imperfect)",
    )
    args = parser.parse_args()
    learned = learn_from_recordings()
    runs: dict[str, list[dict]] = {
        "execution": [],
        "bare": [],
        "torque": [],
        "compare": [],
        "unlocalised": [],
        "scenario": [],
    }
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
        if args.compare_period is not None:
            runs["compare"].append(
                run_execution(learned, args.disposition, args.duration, False, args.compare_period)
            )
        if args.compare_localiser:
            runs["unlocalised"].append(
                run_execution(
                    learned,
                    args.disposition,
                    args.duration,
                    False,
                    args.controller_period,
                    localise=False,
                )
            )
        if args.compare_scenario is not None:
            runs["scenario"].append(
                run_execution(
                    learned,
                    args.disposition,
                    args.duration,
                    False,
                    args.controller_period,
                    scenario=args.compare_scenario,
                )
            )
    ex = max(runs["execution"], key=lambda r: r["rtf"])
    bare = max(runs["bare"], key=lambda r: r["rtf"])
    print(
        f"Execution of the {args.disposition} path, {args.duration:g} s simulated from the "
        f"start (reached formation {ex['formation']}), 1 ms step, hydroelastic, controller "
        f"every {args.controller_period * 1e3:g} ms, best of {max(1, args.repeats)}"
    )
    print(f"{'variant':<44} {'RTF':>6} {'ratio':>6} {'RTFcpu':>7} {'ratio':>6}")

    def row(label: str, key: str) -> None:
        r = max(runs[key], key=lambda r: r["rtf"])
        c = max(runs[key], key=lambda r: r["rtf_cpu"])["rtf_cpu"]
        print(
            f"{label:<44} {r['rtf']:6.2f} {r['rtf'] / bare['rtf']:6.2f} "
            f"{c:7.2f} {c / bare_cpu:6.2f}"
        )

    bare_cpu = max(r["rtf_cpu"] for r in runs["bare"])
    row("bare plant (joint PD replaying the same motion)", "bare")
    row("execution diagram (HDS loop)", "execution")
    if args.split:
        row("the execution's plant inputs open loop", "torque")
        drift = max(r["drift"] for r in runs["torque"])
        print(f"  (input replay's largest joint deviation from the execution: {drift:.2e} rad)")
    if args.compare_period is not None:
        row(f"execution, controller every {args.compare_period * 1e3:g} ms", "compare")
    if args.compare_localiser:
        row("execution without the support localiser", "unlocalised")
    if args.compare_scenario is not None:
        row(f"execution, scenario {args.compare_scenario}", "scenario")
        other = runs["scenario"]
        print(
            f"  (reached formation {max(other, key=lambda r: r['rtf'])['formation']}; "
            f"{args.compare_scenario} / default execution, per repeat: "
            + " ".join(f"{o['rtf'] / e['rtf']:.2f}" for o, e in zip(other, runs["execution"]))
            + ")"
        )
    paired = sorted(e["rtf"] / b["rtf"] for e, b in zip(runs["execution"], runs["bare"]))
    print(
        "execution / bare plant run back to back, per repeat: "
        + " ".join(f"{r:.2f}" for r in paired)
        + f" (median {float(np.median(paired)):.2f})"
    )
    share = ", ".join(f"{k} {v / ex['wall']:.0%}" for k, v in ex["compute"].items())
    print(f"share of the execution's wall time: {share}")
    print("targets: execution RTF >= 1.0; ratio >= 0.60")


if __name__ == "__main__":
    main()
