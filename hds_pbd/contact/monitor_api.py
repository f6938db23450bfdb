"""What every Process Monitor algorithm provides (geometric or learned).

A monitor is a pure step function over an immutable state, so that the LeafSystem keeps the
state in its Context and a recorded time series can be replayed offline with the same code.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

MONITOR_KINDS = ("geometric", "learned")
"""The monitors :func:`hds_pbd.contact.monitors.make_monitor` makes, by name."""

DEFAULT_MONITOR = "learned"
"""The monitor used wherever none is named: the learned one, which reads held-out
demonstrations best and with which the closed loop seats its paths
(``docs/results/monitor.md``, ``docs/results/defaults.md``; on the loop's sensor benchmark,
scripted insertions it was not trained on, the geometric one reads more samples right); the
geometric one is seed 000's interpretable method and the baseline."""


@dataclass(frozen=True)
class MonitorState:
    """The monitor's discrete state γ(k) and its hysteresis bookkeeping.

    Attributes
    ----------
    current
        The recognised contact formation's label (a state id of the task model).
    candidate
        The formation the latest samples point to, while it is not yet accepted.
    count
        How many consecutive samples have pointed to ``candidate``.
    since
        Time (s) at which ``current`` was entered.
    filtered
        The monitor's filtered signals (e.g. a low-passed pose), ``()`` before the first
        sample.
    last_t
        Time (s) of the previous sample (NaN before the first).
    evidence
        Evidence accumulated for ``candidate`` against ``current`` (score units).
    """

    current: str
    candidate: str = ""
    count: int = 0
    since: float = 0.0
    filtered: tuple[float, ...] = ()
    last_t: float = float("nan")
    evidence: float = 0.0


class ContactMonitor(Protocol):
    """A Process Monitor algorithm: r(k) = ψ(x(t)), γ(k) = δ(γ(k-1), r(k))."""

    name: str

    def initial_state(self) -> MonitorState:
        """The state before any sample (the task's start formation)."""
        ...

    def step(
        self, state: MonitorState, t: float, pose: np.ndarray, forces: np.ndarray
    ) -> MonitorState:
        """One sample.

        Parameters
        ----------
        state
            The state after the previous sample.
        t
            Time of the sample, s.
        pose
            Sensed part pose (x m, y m, θ rad, δ m), shape (4,).
        forces
            Sensed load-cell forces, ``(fx, fy)`` of each load cell in the task model's
            order (:attr:`~hds_pbd.contact.geometry.TaskGeometry.load_cells`; the
            spindle's: left x, left y, right x, right y), N, shape (2 n_cells,).
        """
        ...


def run_monitor(
    monitor: ContactMonitor,
    times: Sequence[float],
    poses: np.ndarray,
    forces: np.ndarray,
    start: str | None = None,
    *,
    onset: bool = True,
) -> list[str]:
    """The recognised formation at every sample of a recorded series.

    A monitor running on line can only enter a formation once its hysteresis has
    confirmed it, a few samples after the contact changed. Reading a recording, the
    samples that confirmed it are already known: with ``onset`` (the default) each
    recognised change is stamped at the first of the consecutive samples that pointed to
    the new formation (the hysteresis's run of ``candidate``), so that every sample is
    read as the formation its evidence showed. The changes themselves, and which
    formation each is to, are those of the on-line monitor; only their times move, by at
    most the samples the hysteresis waited (``confirm``, or fewer). ``onset=False`` gives
    the on-line reading, each change at the sample that confirmed it, as the loop's
    Process Monitor sees it.

    Parameters
    ----------
    monitor
        The algorithm.
    times
        Sample times, s, shape (n,).
    poses
        Shape (n, 4).
    forces
        N, shape (n, 2 n_cells): per sample, as :meth:`ContactMonitor.step` takes them.
    start
        The formation the monitor is in before the first sample (default: its
        ``initial_state``, the task's start), as for a monitor running since before the
        series began.
    onset
        Stamp each change at the onset of its evidence (``True``) or at its detection.

    Returns
    -------
    list of str
        The formation at each sample, length n: ``state.current`` after it, with the
        samples of each confirming run relabelled when ``onset``.
    """
    online, stamped = read_both(monitor, times, poses, forces, start)
    return stamped if onset else online


def read_both(
    monitor: ContactMonitor,
    times: Sequence[float],
    poses: np.ndarray,
    forces: np.ndarray,
    start: str | None = None,
) -> tuple[list[str], list[str]]:
    """Both readings of :func:`run_monitor` from one pass of the monitor over the series.

    Parameters
    ----------
    monitor, times, poses, forces, start
        As :func:`run_monitor`'s.

    Returns
    -------
    tuple of list of str
        The on-line reading (``onset=False``) and the one stamped at the onsets
        (``onset=True``), each of length n.
    """
    state = monitor.initial_state()
    if start is not None:
        state = dc.replace(state, current=start)
    online: list[str] = []
    moves: list[tuple[int, int, str]] = []  # (first, k, formation): samples first..k-1
    poses = np.asarray(poses, dtype=float)
    forces = np.asarray(forces, dtype=float)
    # Where the candidate's run began, and where the current formation was entered (-1:
    # before the series). A change moves back to its run's start, but never onto the
    # sample where the formation before it was entered: every visit keeps a sample.
    run_start = entered = -1
    for k, t in enumerate(times):
        new = monitor.step(state, float(t), poses[k], forces[k])
        if new.current != state.current:
            if state.candidate == new.current:
                moves.append((max(run_start, entered + 1), k, new.current))
            entered = run_start = k
        elif new.candidate != state.candidate:
            run_start = k
        state = new
        online.append(state.current)
    stamped = list(online)
    for first, k, formation in moves:
        stamped[first:k] = [formation] * (k - first)
    return online, stamped
