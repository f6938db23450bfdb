"""Monte Carlo experiments: trials per disposition's path, their statistics and a report.

:func:`~hds_pbd.experiment.runner.run_trials` runs one trial function over many specs (a
local process pool or a Dask cluster, resumable, one results row per trial);
:mod:`~hds_pbd.experiment.stats` summarises the rows per path;
:mod:`~hds_pbd.experiment.report` writes the report beside seed 001's Table 2.

Importing this package imports nothing heavy (a worker process imports it to reach
:mod:`~hds_pbd.experiment.worker`); the names below load their modules on first use.
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "RESULT_COLUMNS": "hds_pbd.experiment.runner",
    "load_results": "hds_pbd.experiment.runner",
    "run_trials": "hds_pbd.experiment.runner",
    "summarise": "hds_pbd.experiment.stats",
    "wilson_interval": "hds_pbd.experiment.stats",
    "write_report": "hds_pbd.experiment.report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(_EXPORTS[name]), name)
