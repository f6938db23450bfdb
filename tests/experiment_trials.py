"""Cheap trial functions for the experiment runner's tests (top level, so picklable).

Each returns the row :func:`hds_pbd.execution.run_trial` would, made up from the seed, so
that a trial run twice gives the same row.
"""

import os
import random
import time


def fake_trial(spec):
    """A deterministic pseudo-trial: success, times and counts drawn from the seed."""
    rng = random.Random(f"{spec['path_name']}-{spec['seed']}")
    delay = spec.get("sleep", 0.0)
    if delay:
        time.sleep(delay)
    events = 3 + rng.randrange(3)
    if spec.get("log_dir"):
        _write_logs(spec["log_dir"], spec.get("planned_path", "2-21-1").split("-"))
        if spec.get("replay"):  # as run_trial's Meshcat replay, in miniature
            with open(os.path.join(spec["log_dir"], "replay.html"), "w") as f:
                f.write(f"<html><body>{spec['path_name']}</body></html>\n")
    return {
        "path_name": spec["path_name"],
        "trial": spec["trial"],
        "seed": spec["seed"],
        "success": rng.random() < spec.get("p_success", 0.7),
        "reason": "goal" if rng.random() < 0.5 else "time limit",
        "execution_time": 30.0 + 10.0 * rng.random(),
        "events": events,
        "replans": rng.randrange(2),
        "compute_time": 0.5 + rng.random(),
        "wall_time": delay,
        "path": spec.get("planned_path", "2-21-27-8-1"),
        "realised_path": spec.get("planned_path", "2-21-27-8-1"),
    }


def _write_logs(log_dir, states):
    """An event log and a timeline that walk through ``states``, 1 s each."""
    os.makedirs(log_dir, exist_ok=True)
    with open(os.path.join(log_dir, "timeline.csv"), "w") as f:
        f.write("t,formation,x,y,theta,fl_x,fl_y,fr_x,fr_y\n")
        for k in range(10 * len(states)):
            t = 0.1 * k
            f.write(f"{t:.1f},{states[k // 10]},0,0,0,{k % 3},0,{k % 5},0\n")
    with open(os.path.join(log_dir, "events.csv"), "w") as f:
        f.write("time,from,to,label,x,y,theta,delta,fl_x,fl_y,fr_x,fr_y\n")
        for k, (a, b) in enumerate(zip(states, states[1:])):
            f.write(f"{k + 1}.0,{a},{b},{a}->{b},0,0,0,0,0,0,0,0\n")


def dying_trial(spec):
    """Like :func:`fake_trial`, but trials listed in ``spec["die_on"]`` kill their process."""
    if spec["trial"] in spec.get("die_on", ()):
        time.sleep(0.05)
        os._exit(7)
    return fake_trial(spec)


def raising_trial(spec):
    """Like :func:`fake_trial`, but trials listed in ``spec["raise_on"]`` raise."""
    if spec["trial"] in spec.get("raise_on", ()):
        raise RuntimeError(f"controller diverged in trial {spec['trial']}")
    return fake_trial(spec)


def specs(names=("time", "effort"), n=4, **extra):
    """``n`` specs per path name, seeds 100 + trial."""
    return [
        {"path_name": name, "trial": k, "seed": 100 + k, **extra}
        for name in names
        for k in range(n)
    ]


def dead_trial(spec):
    """A trial whose process dies every time (a worker killed under it)."""
    time.sleep(0.05)
    os._exit(7)


def slow_trial(spec):
    """A trial that takes a minute (to be killed while it runs)."""
    time.sleep(60)
    return fake_trial(spec)


def exiting_trial(spec):
    """A trial whose code calls ``sys.exit`` (as pydrake does on a failed internal check)."""
    raise SystemExit("Failure at prismatic_spring.cc:25: condition 'stiffness >= 0' failed")
