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
    (1, "reliability", "6f155bfc269e56888bc16df19a0354f7efb025c0af9b826351116eb3d73ba4c5"),
    (2, "time", "48fc031edcbffd73b187a9e46ebe71985123e3b832ca6831a93c293ae180822c"),
    (3, "even", "b7d14ecc72d5c74b875306a953d4916e7b0bf04664674b8fd6e8d8b0e57a741a"),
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
