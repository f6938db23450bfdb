"""Per-path statistics of a results table: success rate with a Wilson interval, means, spreads.

Infrastructure failures (the worker died, not the method) are counted apart and left out of
every other figure; a trial whose trial function raised counts as a failed trial (and is
counted in ``errors`` too).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

Z_95 = 1.959963984540054
"""The two-sided 95 % quantile of the standard normal distribution."""

SUMMARY_COLUMNS = (
    "path_name",
    "path",
    "n",
    "successes",
    "success_rate",
    "ci_low",
    "ci_high",
    "exec_time_mean",
    "exec_time_std",
    "exec_time_all_mean",
    "exec_time_all_std",
    "events_mean",
    "events_std",
    "events_per_planned",
    "replans_mean",
    "replans_std",
    "restarted",
    "monitor_agreement_mean",
    "compute_time_mean",
    "compute_time_std",
    "wall_time_mean",
    "errors",
    "infra_failures",
)
"""The columns of :func:`summarise`. ``exec_time_*`` are over successful trials,
``exec_time_all_*`` over all counted trials; ``*_std`` are sample standard deviations
(ddof 1, NaN for fewer than 2 values). ``events_per_planned`` is the median over trials of
the events realised per event of the planned path (1: the plan went as planned).
``restarted`` counts the trials in which the robot went back to its start to try again
(``restarts`` > 0 in a row's ``extra`` JSON). ``monitor_agreement_mean`` is the mean over
trials of the fraction of a trial's checks at which the Process Monitor read the true
formation (``monitor_agreement`` in ``extra``; NaN where no row has it)."""


def _extra_number(extra: object, key: str) -> float | None:
    """The number ``key`` of a row's ``extra`` JSON (``None`` when absent or unreadable)."""
    if isinstance(extra, str) and extra:
        try:
            value = json.loads(extra)
        except ValueError:
            return None
        number = value.get(key) if isinstance(value, dict) else None
        if isinstance(number, (int, float)) and not isinstance(number, bool):
            return float(number)
    return None


def _restarts(extra: object) -> int:
    """``restarts`` from a row's ``extra`` JSON (0 when absent or unreadable)."""
    value = _extra_number(extra, "restarts")
    return 0 if value is None else int(value)


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    successes, n
        Successes out of ``n`` trials, ``0 <= successes <= n``.
    z
        Normal quantile (default: 95 % two-sided).

    Returns
    -------
    tuple of float
        ``(low, high)`` within [0, 1]; ``(nan, nan)`` when ``n == 0``.
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # At the ends the bound is exactly 0 or 1 (rounding would put it a hair inside).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return (low, high)


def _mean_std(values: pd.Series) -> tuple[float, float]:
    v = pd.to_numeric(values, errors="coerce").dropna().to_numpy(dtype=float)
    if v.size == 0:
        return (math.nan, math.nan)
    return (float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else math.nan)


def _most_common(values: pd.Series) -> str:
    v = [s for s in values.astype(str) if s and s != "nan"]
    if not v:
        return ""
    counts = pd.Series(v).value_counts(sort=False)
    return str(counts.idxmax())


def _events_per_planned(trials: pd.DataFrame) -> float:
    """Median over ``trials`` of realised events per planned event (NaN without data)."""
    if "events" not in trials or "path" not in trials or trials.empty:
        return math.nan
    planned = trials["path"].astype(str).str.count("-")
    realised = pd.to_numeric(trials["events"], errors="coerce")
    ratio = (realised / planned.where(planned > 0)).dropna()
    return float(ratio.median()) if len(ratio) else math.nan


def summarise(results: pd.DataFrame, order: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per path name: the columns of :data:`SUMMARY_COLUMNS`.

    Parameters
    ----------
    results
        Rows as :func:`~hds_pbd.experiment.runner.run_trials` writes them (at least
        ``path_name`` and ``success``; the other columns are used where present).
    order
        Path names in the order wanted; names without rows get ``n = 0``. Default: order of
        first appearance.
    """
    names = list(order) if order is not None else list(dict.fromkeys(results["path_name"]))
    rows = []
    for name in names:
        group = results[results["path_name"] == name]
        infra = (
            group["infra_failure"].astype(bool)
            if "infra_failure" in group
            else pd.Series(False, index=group.index)
        )
        counted = group[~infra]
        ok = counted[counted["success"].astype(bool)]
        n, k = len(counted), len(ok)
        low, high = wilson_interval(k, n)
        row = {
            "path_name": name,
            "path": _most_common(counted["path"]) if "path" in counted else "",
            "n": n,
            "successes": k,
            "success_rate": k / n if n else math.nan,
            "ci_low": low,
            "ci_high": high,
            "errors": int(counted["error"].astype(bool).sum()) if "error" in counted else 0,
            "infra_failures": int(infra.sum()),
        }

        def col(frame: pd.DataFrame, c: str) -> pd.Series:
            return frame[c] if c in frame else pd.Series(dtype=float)

        row["exec_time_mean"], row["exec_time_std"] = _mean_std(col(ok, "execution_time"))
        row["exec_time_all_mean"], row["exec_time_all_std"] = _mean_std(
            col(counted, "execution_time")
        )
        for c in ("events", "replans", "compute_time"):
            row[f"{c}_mean"], row[f"{c}_std"] = _mean_std(col(counted, c))
        row["wall_time_mean"] = _mean_std(col(counted, "wall_time"))[0]
        row["events_per_planned"] = _events_per_planned(counted)
        row["restarted"] = int(sum(_restarts(x) > 0 for x in col(counted, "extra")))
        agreement = [_extra_number(x, "monitor_agreement") for x in col(counted, "extra")]
        row["monitor_agreement_mean"] = _mean_std(
            pd.Series([a for a in agreement if a is not None], dtype=float)
        )[0]
        rows.append(row)
    out = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    for c in ("n", "successes", "restarted", "errors", "infra_failures"):
        out[c] = out[c].astype(np.int64)
    return out
