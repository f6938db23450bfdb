"""Measure how deep an end face of the spindle sinks in when tilted against a support edge.

The geometric monitor tells the two vertices of one end face on one support edge apart by
the height of the upper vertex over the lower one, Δ: the upper one touches (as the ground
truth counts it, within ``contact_gap``) once ``Δ - sink <= contact_gap``, where ``sink`` is
how far the lower vertex has sunk into the compliant contact. This script simulates
scripted insertions of the free spindle (hydroelastic contact, 1 ms steps; other tilts,
squeezes, speeds and seeds than ``scripts/bench_monitor.py`` scores the monitor on), takes
every sample where one end face leans on one support edge (lower vertex in overlap, upper
vertex apart, nothing else touching that support, more than 1 N on it), and fits

    sink = k F^alpha (Δ / w)^beta

by least squares on the logarithms, F the support's measured force averaged over 21 ms
(N), w the face's width. Prints the fit, its residuals near the threshold, and the value
to put in ``GeometricMonitorConfig.face_sink``.

Usage::

    python scripts/calibrate_face_sink.py [--motions 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_monitor import NOISE, simulate  # noqa: E402

from hds_pbd.contact.formations import load_spindle_catalogue  # noqa: E402
from hds_pbd.contact.geometry import TaskGeometry  # noqa: E402
from hds_pbd.contact.labelling import EDGE_MARGIN  # noqa: E402
from hds_pbd.contact.monitors import end_face_pairs  # noqa: E402

#: (tilt rad, squeeze m, duration s): none of them among the monitor benchmark's motions.
CALIBRATION_MOTIONS = [(-0.15, 0.022, 9.0), (-0.33, 0.038, 10.0), (-0.24, 0.027, 8.0)]


def face_samples(geometry: TaskGeometry, poses: np.ndarray, forces: np.ndarray, truth: list):
    """(sink m, Δ m, F N) of the samples where one end face leans on one support edge."""
    catalogue = load_spindle_catalogue()
    prims = geometry.primitives
    pairs = end_face_pairs(geometry)
    kernel = np.ones(21) / 21
    magnitude = np.stack(
        [
            np.convolve(np.hypot(forces[:, 0], forces[:, 1]), kernel, "same"),
            np.convolve(np.hypot(forces[:, 2], forces[:, 3]), kernel, "same"),
        ],
        1,
    )
    rows = []
    for k, (pose, fid) in enumerate(zip(poses, truth)):
        d, along, _ = geometry.distances_one(pose)
        touching = set(catalogue.by_id(fid).primitives)
        for i, j in pairs:
            side = prims[i].side
            others = {p for p in touching if geometry.primitives[geometry.index[p]].side == side}
            if not others <= {prims[i].label, prims[j].label}:
                continue
            (lo, low), (hi, _) = sorted(((d[i], i), (d[j], j)))
            force = magnitude[k, 0 if side == "left" else 1]
            on_edge = -EDGE_MARGIN <= along[low] <= 1.0 + EDGE_MARGIN  # the lower vertex
            if lo < 0 < hi and on_edge and force > 1.0:
                rows.append((-lo, hi - lo, force))
    return np.array(rows).reshape(-1, 3)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--motions", type=int, default=len(CALIBRATION_MOTIONS))
    args = parser.parse_args(argv)
    geometry = TaskGeometry()
    width = 2.0 * geometry.radius
    samples = []
    for i, (tilt, squeeze, duration) in enumerate(CALIBRATION_MOTIONS[: args.motions]):
        name = f"calibration tilt={tilt:+.2f} squeeze={squeeze * 1e3:.0f}mm {duration:.0f}s"
        print(f"simulating {name}", file=sys.stderr)
        poses: list = []
        rec, _ = simulate(
            name,
            duration=duration,
            tilt=tilt,
            squeeze=squeeze,
            seed=300 + i,
            noise=NOISE,
            true_poses=poses,
        )
        samples.append(face_samples(geometry, np.array(poses), rec.forces, list(rec.truth)))
    sink, delta, force = np.concatenate(samples).T
    if len(sink) < 10:
        print(f"only {len(sink)} samples of a face leaning on an edge: no fit")
        return 1
    x = np.column_stack([np.ones_like(sink), np.log(force), np.log(delta / width)])
    coef, *_ = np.linalg.lstsq(x, np.log(sink), rcond=None)
    k, alpha, beta = float(np.exp(coef[0])), float(coef[1]), float(coef[2])
    residual = sink - k * force**alpha * (delta / width) ** beta
    near = (delta > 0.1e-3) & (delta < 0.35e-3)
    print(f"{len(sink)} samples; F {force.min():.1f}-{force.max():.1f} N, ", end="")
    print(f"Δ {delta.min() * 1e3:.3f}-{delta.max() * 1e3:.3f} mm")
    print(f"sink = {k:.3g} F^{alpha:.3f} (Δ/w)^{beta:.3f} m  (w = {width * 1e3:.0f} mm)")
    print(
        f"residual: std {residual.std() * 1e6:.1f} µm, largest {np.abs(residual).max() * 1e6:.1f}"
        f" µm; near the threshold (Δ 0.10-0.35 mm, {int(near.sum())} samples): std "
        f"{residual[near].std() * 1e6:.1f} µm"
    )
    print(f"face_sink = ({k:.2g}, {alpha:.2f}, {beta:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
