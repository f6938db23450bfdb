"""Three seeded, perturbed closed-loop trials give the same event logs, byte for byte.

The files in ``tests/data/event_logs/`` (and the timelines' SHA-256 below) were recorded
before the package's layout changed (station, cli and demonstration packages, split
modules) and must not change with a restructuring. After a deliberate change of
behaviour, record them anew with ``HDS_PBD_RECORD_EVENT_LOGS=1`` and say why in the
commit.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from hds_pbd.execution import run_trial

DATA = Path(__file__).resolve().parent / "data" / "event_logs"

# seed, disposition, SHA-256 of the run's timeline.csv (one row every 10 ms)
TRIALS = (
    (1, "reliability", "4b9b0ce436c0e423f64bd7bb315556fe5680ac9fd8d1197a924f5a520c934776"),
    (2, "time", "96abde68d61d1b3ebfb335acffcebec208202ebab99688362c4f42c3a7e80574"),
    (3, "even", "f069b3b60776dc2fcaab2f6cff3f0fe23d43d8eb1f1012c48cce9720dbe9b75b"),
)
TIME_LIMIT_S = 20.0  # each of the three seats within it


@pytest.mark.parametrize(("seed", "disposition", "timeline_sha256"), TRIALS)
def test_seeded_trial_logs_the_recorded_events(seed, disposition, timeline_sha256, tmp_path):
    row = run_trial(
        {
            "path_name": disposition,
            "trial": 0,
            "seed": seed,
            "perturb": "default",
            "config": {"time_limit_s": TIME_LIMIT_S},
            "log_dir": str(tmp_path),
        }
    )
    events = (tmp_path / "events.csv").read_bytes()
    timeline = hashlib.sha256((tmp_path / "timeline.csv").read_bytes()).hexdigest()
    expected = DATA / f"seed{seed}.csv"
    if os.environ.get("HDS_PBD_RECORD_EVENT_LOGS"):
        expected.write_bytes(events)
        pytest.skip(f"recorded {expected.name}; timeline SHA-256 {timeline}")
    assert row["success"] and row["reason"] == "seated"
    assert events == expected.read_bytes()
    assert timeline == timeline_sha256
