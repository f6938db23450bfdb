"""A simulated person's plans: segments, strategies and the person's style.

A plan is a list of :class:`Move` (blend to a pose), :class:`Guarded` (move at a velocity
until a support force or a compression is felt) and :class:`Hold` segments, read from a
sketch file (:mod:`hds_pbd.demonstration.waypoints`; the spindle's strategies of seed
001's Table 1 are shipped as such files); :class:`Style` is the person's seeded
inconsistency.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence

import numpy as np

from hds_pbd.errors import InputError

HEAD_STRATEGIES = ("direct-head", "guided", "delayed")
"""Head-insertion strategies of seed 001's Table 1."""


BODY_STRATEGIES = ("push-forward", "creep-over", "direct-body")
"""Body-insertion strategies of seed 001's Table 1."""


@dc.dataclass(frozen=True)
class Strategy:
    """A demonstration's strategy: one head-insertion and one body-insertion strategy."""

    head: str
    body: str

    def text(self) -> str:
        """``"head=guided,body=push-forward"``."""
        return f"head={self.head},body={self.body}"


def parse_strategy(text: str) -> Strategy:
    """Parse ``"head=NAME,body=NAME"`` (either order, spaces allowed).

    Raises
    ------
    InputError
        On a missing or repeated key, an unknown key, or an unknown strategy name, naming
        the known ones.
    """
    if not isinstance(text, str) or not text.strip():
        raise InputError(
            "empty strategy; expected head=NAME,body=NAME", field="--strategy", value=text
        )
    parts: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise InputError("expected head=NAME,body=NAME", field="--strategy", value=item.strip())
        if key not in ("head", "body"):
            raise InputError(
                f"unknown key {key!r} (keys: head, body)", field="--strategy", value=text
            )
        if key in parts:
            raise InputError(f"{key} given twice", field="--strategy", value=text)
        known = HEAD_STRATEGIES if key == "head" else BODY_STRATEGIES
        if value not in known:
            raise InputError(
                f"unknown {key} strategy {value!r} (known: {', '.join(known)})",
                field="--strategy",
                value=text,
            )
        parts[key] = value
    for key in ("head", "body"):
        if key not in parts:
            raise InputError(f"missing {key}=NAME", field="--strategy", value=text)
    if parts["head"] == "delayed" and parts["body"] != "direct-body":
        raise InputError(
            "head=delayed seats the body first, straight into the right rebate: "
            "it combines with body=direct-body only",
            field="--strategy",
            value=text,
        )
    return Strategy(head=parts["head"], body=parts["body"])


@dc.dataclass(frozen=True)
class Move:
    """Blend the hand (cosine profile) to a pose.

    Attributes
    ----------
    target
        (x m, y m, θ rad) of the spindle frame; with ``relative``, an offset from the
        segment's start.
    duration
        s (before the style's speed factor).
    relative
        Whether ``target`` is an offset.
    wiggle
        Whether the style's wiggle applies (free moves only).
    pivot
        A world point (x m, y m): the origin's distance and bearing from it are blended
        instead of its coordinates (an arc about the point, e.g. about the head contact).
    """

    target: tuple[float, float, float]
    duration: float
    relative: bool = False
    wiggle: bool = False
    pivot: tuple[float, float] | None = None


@dc.dataclass(frozen=True)
class Guarded:
    """Move at a constant velocity until a contact is felt (a contact-seeking move).

    Attributes
    ----------
    velocity
        (ẋ m/s, ẏ m/s, θ̇ rad/s), before the style's speed factor.
    side
        ``"left"``, ``"right"`` or ``"any"``: whose measured force stops the move.
    force
        Stop when that side's measured force magnitude exceeds this, N; ``0`` for no force
        guard.
    delta
        Stop when the measured compression exceeds this, m; ``0`` for no compression guard.
    timeout
        Longest duration, s (before the speed factor); the move then ends anyway.
    retry
        Whether the style may back off and retry once this guard has fired.
    pivot
        A world point (x m, y m): then the move is a rotation about it at θ̇ (the
        velocity's x, y parts are ignored).
    """

    velocity: tuple[float, float, float]
    side: str = "any"
    force: float = 0.0
    delta: float = 0.0
    timeout: float = 2.0
    retry: bool = False
    pivot: tuple[float, float] | None = None


@dc.dataclass(frozen=True)
class Hold:
    """Keep the current desired pose for ``duration`` s (before the speed factor)."""

    duration: float


Segment = Move | Guarded | Hold


@dc.dataclass(frozen=True)
class Style:
    """The human-like inconsistency of one demonstration.

    Attributes
    ----------
    speed
        Speed factor, 1 (durations are divided by it, velocities multiplied).
    wiggle
        Amplitudes of the wiggle on free moves: x, y (m), θ (rad).
    wiggle_hz
        Wiggle frequencies of x, y, θ, Hz.
    hesitations
        Pause before each segment, s, one per segment (0 for none).
    retries
        Per segment: whether a back-off and retry follows it (for guarded moves with
        ``retry``).
    backoff
        Back-off distance along the guarded move's reverse direction, m.
    """

    speed: float = 1.0
    wiggle: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wiggle_hz: tuple[float, float, float] = (1.3, 1.7, 1.1)
    hesitations: tuple[float, ...] = ()
    retries: tuple[bool, ...] = ()
    backoff: float = 0.006


def draw_style(seed: int, n_segments: int) -> Style:
    """A seeded random :class:`Style` for a plan of ``n_segments`` segments."""
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, 5])
    hes = np.where(rng.random(n_segments) < 0.25, rng.uniform(0.15, 0.5, n_segments), 0.0)
    return Style(
        speed=float(rng.uniform(0.8, 1.25)),
        wiggle=(
            float(rng.uniform(0.3e-3, 1.2e-3)),
            float(rng.uniform(0.3e-3, 1.2e-3)),
            float(rng.uniform(0.003, 0.012)),
        ),
        wiggle_hz=tuple(float(v) for v in rng.uniform(0.8, 2.2, 3)),
        hesitations=tuple(float(v) for v in hes),
        retries=tuple(bool(v) for v in rng.random(n_segments) < 0.3),
        backoff=float(rng.uniform(0.004, 0.008)),
    )


def _expand(plan: Sequence[Segment], style: Style) -> list[Segment]:
    """The plan with the style's hesitations and back-off-and-retry segments inserted."""
    out: list[Segment] = []
    for k, seg in enumerate(plan):
        pause = style.hesitations[k] if k < len(style.hesitations) else 0.0
        if pause > 0.0:
            out.append(Hold(pause))
        out.append(seg)
        retry = style.retries[k] if k < len(style.retries) else False
        if isinstance(seg, Guarded) and seg.retry and retry and seg.pivot is None:
            v = np.array(seg.velocity[:2])
            n = float(np.linalg.norm(v))
            if n > 0:
                back = -v / n * style.backoff
                out.append(Move((float(back[0]), float(back[1]), 0.0), 0.4, relative=True))
                out.append(Hold(0.2))
                out.append(dc.replace(seg, retry=False))
    return out


def _count_retries(plan: Sequence[Segment]) -> int:
    """Back-offs and retries in an expanded plan (a guarded move, a back-off, a pause and
    the same guarded move again)."""
    return sum(
        1
        for k in range(len(plan) - 3)
        if isinstance(plan[k], Guarded)
        and isinstance(plan[k + 3], Guarded)
        and dc.replace(plan[k], retry=False) == plan[k + 3]
    )


def _arc(p0: np.ndarray, p1: np.ndarray, pivot: np.ndarray, b: float, db: float):
    """Pose and velocity at blend ``b`` (rate ``db``, 1/s) of an arc about ``pivot``."""
    r0, r1 = p0[:2] - pivot, p1[:2] - pivot
    rho0, rho1 = float(np.hypot(*r0)), float(np.hypot(*r1))
    phi0 = math.atan2(r0[1], r0[0])
    dphi = math.remainder(math.atan2(r1[1], r1[0]) - phi0, 2 * math.pi)
    rho, phi = rho0 + b * (rho1 - rho0), phi0 + b * dphi
    e = np.array([math.cos(phi), math.sin(phi)])
    e_perp = np.array([-e[1], e[0]])
    pose = np.array([*(pivot + rho * e), p0[2] + b * (p1[2] - p0[2])])
    v_xy = db * ((rho1 - rho0) * e + rho * dphi * e_perp)
    vel = np.array([*v_xy, db * (p1[2] - p0[2])])
    return pose, vel


def _plan_duration(plan: Sequence[Segment], speed: float) -> float:
    """Longest time the plan can take, s (every guarded move timing out)."""
    total = 0.0
    for seg in plan:
        if isinstance(seg, Guarded):
            total += seg.timeout
        else:
            total += seg.duration
    return total / speed
