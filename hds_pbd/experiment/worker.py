"""What a worker process runs for one trial; imports nothing but the standard library.

Kept apart from :mod:`hds_pbd.experiment.runner` (which imports pandas) so that a new
worker process starts in milliseconds plus the import of the trial function's own module.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable, Mapping
from typing import Any


def call_trial(trial_fn: Callable[[dict], Mapping[str, Any]], spec: dict) -> dict[str, Any]:
    """Run ``trial_fn(spec)``; an exception it raises becomes part of the answer.

    Returns
    -------
    dict
        ``row`` (the trial's dict, or ``None``), ``error`` (``"Type: message"`` or ``None``),
        ``wall_time`` (s) and ``worker`` (``host:pid``).
    """
    t0 = time.perf_counter()
    row: Any = None
    error = None
    try:
        row = trial_fn(spec)
        if not isinstance(row, Mapping):
            error = f"TypeError: the trial function returned {type(row).__name__}, not a dict"
            row = None
    except Exception as e:  # noqa: BLE001 (recorded in the row: a failed trial)
        error = f"{type(e).__name__}: {e}"
    return {
        "row": None if row is None else dict(row),
        "error": error,
        "wall_time": time.perf_counter() - t0,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
