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
        "path": "2-21-27-8-1",
        "realised_path": "2-21-27-8-1",
    }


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
