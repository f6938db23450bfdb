"""A CPU-bound stand-in trial: the runner's infrastructure exercised without a simulator.

``hds-pbd experiment --trial-fn hds_pbd.experiment.reference:reference_trial`` runs the
whole experiment (planning, trials, report) with it, and ``scripts/bench_experiment.py``
measures the runner's parallel speed-up with it where the closed-loop execution is not
available. Its rows are made up from the seed: they say nothing about any path.
"""

from __future__ import annotations

import math
import random
import time
from typing import Any


def reference_trial(spec: dict[str, Any]) -> dict[str, Any]:
    """Integrate a damped pendulum for ``spec["work"]`` steps (default 2 000 000), in pure
    Python (about 0.1 s of CPU per million steps), and return a row of the execution's
    contract.

    ``success`` and the counts are drawn from ``spec["seed"]``; ``execution_time`` is the
    pendulum's simulated time; ``compute_time`` and ``wall_time`` the CPU and wall time.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    rng = random.Random(spec["seed"])
    steps = int(spec.get("work", 2_000_000))
    dt = 1e-4
    q, v = 0.5 + 0.1 * rng.random(), 0.0
    for _ in range(steps):
        v += dt * (-9.81 * math.sin(q) - 0.3 * v)
        q += dt * v
    path = str(spec.get("planned_path") or "2-21-27-8-54-47-1")
    return {
        "path_name": spec["path_name"],
        "trial": spec["trial"],
        "seed": spec["seed"],
        "success": rng.random() < 0.8,
        "reason": "reference trial" if math.isfinite(q) else "diverged",
        "execution_time": steps * dt,
        "events": len(path.split("-")) - 1,
        "replans": rng.randrange(2),
        "compute_time": time.process_time() - c0,
        "wall_time": time.perf_counter() - t0,
        "path": path,
        "realised_path": path,
    }
