"""The sensors' noise: zero-mean Gaussian, a pure function of the seed and the time.

A reading is the plant's signal plus noise held for one sensor period. Period ``k =
floor(t / period)`` lies in noise block ``b = k // noise_block``; the draws of a whole
block come at once from one generator seeded with ``(seed, b)``, row ``k % noise_block``
being period k's. The noise is thus reproducible, the same whichever order or how often
the outputs are evaluated, and kept nowhere but in the time itself. ``noise_block = 1``
(the default) is the stream the shipped demonstrations were recorded with, one generator
per period; a block of 1000 periods makes a reading's noise an array index instead of a
generator (a ~10-100 µs construction) per period.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["NoiseStream", "check_noise_block", "noise_sample"]

_SEED_MASK = 0xFFFFFFFF


def check_noise_block(noise_block) -> int:
    """``noise_block`` as an int, or ``ValueError`` unless it is an integer >= 1."""
    if isinstance(noise_block, bool) or not isinstance(noise_block, (int, np.integer)):
        raise ValueError(f"noise_block must be an integer >= 1, got {noise_block!r}")
    if noise_block < 1:
        raise ValueError(f"noise_block must be an integer >= 1, got {noise_block!r}")
    return int(noise_block)


def _period_index(t: float, period: float) -> int:
    return int(math.floor(t / period + 1e-9))


def noise_sample(
    seed: int, t: float, period: float, std: np.ndarray, noise_block: int = 1
) -> np.ndarray:
    """The noise a sensor adds at time ``t``.

    Parameters
    ----------
    seed : int
        Stream seed (its low 32 bits are used).
    t : float
        Time, s.
    period : float
        Sample-and-hold period, s.
    std : numpy.ndarray
        Standard deviation per component (units of the signal).
    noise_block : int
        Periods drawn at once from one generator seeded ``(seed, block index)``; 1 draws
        each period from a generator seeded ``(seed, k)``.

    Returns
    -------
    numpy.ndarray, shape like ``std``
        Gaussian, zero mean; a new array.
    """
    std = np.asarray(std, dtype=float)
    if not np.any(std > 0.0):
        return np.zeros_like(std)
    block = check_noise_block(noise_block)
    b, row = divmod(_period_index(t, period), block)
    normals = _unit_normal_block(int(seed) & _SEED_MASK, b, std.size, block)[row]
    return normals.reshape(std.shape) * std


@functools.lru_cache(maxsize=16)
def _unit_normal_block(seed: int, b: int, n: int, block: int) -> np.ndarray:
    """Standard normal draws (block, n) of block ``b`` of stream ``seed``: a pure function of
    its arguments, memoised because both load cells, and every output evaluation within a
    block, ask for the same draws. With ``block = 1`` the row is
    ``default_rng([seed, b]).standard_normal(n)``, the per-period stream."""
    out = np.random.default_rng([seed, b]).standard_normal((block, n))
    out.flags.writeable = False
    return out


class NoiseStream:
    """A sensor's noise stream (immutable): :func:`noise_sample` as a cheap row lookup."""

    __slots__ = ("_seed", "_period", "_block", "_std", "_zero")

    def __init__(self, seed: int, period: float, std: np.ndarray, noise_block: int) -> None:
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period!r}")
        self._seed = int(seed) & _SEED_MASK
        self._period = float(period)
        self._block = check_noise_block(noise_block)
        self._std = np.asarray(std, dtype=float).ravel().copy()
        self._std.flags.writeable = False
        self._zero = None
        if not np.any(self._std > 0.0):
            self._zero = np.zeros(self._std.size)
            self._zero.flags.writeable = False

    def at(self, t: float) -> np.ndarray:
        """The noise at time ``t`` (s), shape (n,), read-only; equal to
        ``noise_sample(seed, t, period, std, noise_block)``."""
        if self._zero is not None:
            return self._zero
        b, row = divmod(int(math.floor(t / self._period + 1e-9)), self._block)
        return _scaled_block(self, b)[row]


@functools.lru_cache(maxsize=16)
def _scaled_block(noise: NoiseStream, b: int) -> np.ndarray:
    """Block ``b`` of a stream times its ``std`` per column, read-only (what a sensor adds).
    Keyed by the stream object itself (hashed by identity: cheap), so that a lookup per
    sensor evaluation costs no hashing of the stream's parameters."""
    normals = _unit_normal_block(noise._seed, b, noise._std.size, noise._block)
    out = normals * noise._std
    out.flags.writeable = False
    return out
