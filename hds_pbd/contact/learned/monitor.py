"""The learned Process Monitor (:class:`LearnedMonitor`) and its tuning
(:class:`LearnedMonitorConfig`): the monitor protocol over the net's probabilities."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    FormationCatalogue,
    load_spindle_catalogue,
)
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.learned.features import FeatureMap, _check_alpha, context_reference
from hds_pbd.contact.learned.mlp import MLP, train_mlp
from hds_pbd.contact.learned.training import LabelledSamples
from hds_pbd.contact.monitor_api import MonitorState
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.errors import InputError

FORMAT_VERSION = 2
"""Version of the ``.npz`` weights layout written by :meth:`LearnedMonitor.save`."""


@dataclass(frozen=True)
class LearnedMonitorConfig:
    """Tuning of the learned monitor.

    Attributes
    ----------
    confirm
        Consecutive samples a new formation must win before it is accepted (twice as many
        when it is not a neighbour of the current formation).
    margin
        A sample counts as a win for a new formation only when its probability exceeds the
        current formation's by this much (so that two formations the signals hardly tell
        apart do not chatter).
    neighbours_only
        Only the current formation's neighbours in the catalogue's events (and the current
        formation itself) may win a sample: the softmax is restricted to them.
    sure_confirm
        With ``sure_confirm >= 1``, a new formation is also accepted after this many
        consecutive *sure* wins (each by a probability margin of at least ``sure_margin``;
        twice as many when it is not a neighbour), so that clear events are detected sooner
        than ambiguous ones; 0: off.
    sure_margin
        The margin of a sure win.
    """

    confirm: int = 4
    margin: float = 0.6
    neighbours_only: bool = False
    sure_confirm: int = 0
    sure_margin: float = 0.9


class LearnedMonitor:
    """The learned Process Monitor (a :class:`~hds_pbd.contact.monitor_api.ContactMonitor`).

    Parameters
    ----------
    net
        The trained perceptron; its outputs are ``ids`` in order.
    ids
        Formation id of each output node.
    catalogue
        The task's formations (for the neighbours used by the hysteresis).
    noise
        Expected sensor noise (scales the features unless ``feature_noise`` is given).
    config
        Tuning.
    geometry
        The task geometry.
    feature_noise
        The noise the features are scaled by (default: ``noise``); a trained net reads
        best with the noise it was trained with.
    sources
        What it was trained on, for the record (``"synthetic seed=0 ..."``, recording
        names); saved with the weights.
    context
        Whether the features hold the temporal context (see :class:`FeatureMap`); the
        net's first layer must fit.
    context_alpha
        The context's reference (see :func:`context_reference`).
    """

    name = "learned"

    def __init__(
        self,
        net: MLP,
        ids: Sequence[str],
        catalogue: FormationCatalogue | None = None,
        noise: NoiseModel | None = None,
        config: LearnedMonitorConfig | None = None,
        geometry: TaskGeometry | None = None,
        sources: Sequence[str] = (),
        feature_noise: NoiseModel | None = None,
        context: bool = True,
        context_alpha: float = 1.0,
    ) -> None:
        self.net = net
        self.context_alpha = _check_alpha(context_alpha)
        self.sources = tuple(str(s) for s in sources)
        self.ids = tuple(str(i) for i in ids)
        self.catalogue = catalogue or load_spindle_catalogue()
        self.noise = noise or NoiseModel()
        self.config = config or LearnedMonitorConfig()
        self.geometry = geometry or TaskGeometry()
        self.features = FeatureMap(self.geometry, feature_noise or self.noise, context)
        # The signals of one sample: the pose and the load cells' forces.
        self._m = 4 + self.features.n_forces
        if net.weights[0].shape[0] != self.features.size:
            raise ValueError(
                f"net takes {net.weights[0].shape[0]} features, the feature map makes "
                f"{self.features.size}"
            )
        if net.weights[-1].shape[1] != len(self.ids):
            raise ValueError(f"net has {net.weights[-1].shape[1]} outputs for {len(self.ids)} ids")
        self._index = {fid: k for k, fid in enumerate(self.ids)}
        self._neighbours: dict[str, set[str]] = {f.id: set() for f in self.catalogue.formations}
        for a, b in self.catalogue.events:
            self._neighbours.setdefault(a, set()).add(b)
        # Per current formation: the output nodes it may go to (itself and its neighbours).
        self._allowed: dict[str, np.ndarray] = {}

    @classmethod
    def train(
        cls,
        samples: LabelledSamples,
        catalogue: FormationCatalogue | None = None,
        *,
        noise: NoiseModel | None = None,
        geometry: TaskGeometry | None = None,
        config: LearnedMonitorConfig | None = None,
        ids: Sequence[str] | None = None,
        sources: Sequence[str] = (),
        context: bool = True,
        context_alpha: float = 1.0,
        **train_options: object,
    ) -> LearnedMonitor:
        """Train a monitor on labelled samples (synthetic, recorded, or both concatenated).

        Parameters
        ----------
        samples
            The training set; see :func:`synthetic_training_set`,
            :func:`recording_training_set` and :meth:`LabelledSamples.concatenate`.
        ids
            Output formation ids (default: every formation of the catalogue, in order).
        sources
            What the samples came from, kept with the monitor (see :attr:`sources`).
        context
            Give the net the temporal context (see :class:`FeatureMap`).
        context_alpha
            What the context compares each sample with (see :func:`context_reference`); the
            samples' ``previous_poses`` and ``previous_forces`` must have been made with it.
        train_options
            Passed to :func:`train_mlp` (``hidden``, ``epochs``, ``seed``, ...).

        Raises
        ------
        InputError
            On a label that is not one of ``ids``.
        """
        cat = catalogue or load_spindle_catalogue()
        g = geometry or TaskGeometry()
        model = noise or NoiseModel()
        out_ids = tuple(ids) if ids is not None else tuple(f.id for f in cat.formations)
        index = {fid: k for k, fid in enumerate(out_ids)}
        unknown = sorted({label for label in samples.labels if label not in index})
        if unknown:
            raise InputError("training label is not a formation id", field="truth", value=unknown)
        fmap = FeatureMap(g, model, context)
        x = fmap.transform(samples.poses, samples.forces, *samples.previous())
        y = np.array([index[label] for label in samples.labels], dtype=int)
        train_options.setdefault("sample_weight", samples.weights)
        net = train_mlp(x, y, len(out_ids), **train_options)  # type: ignore[arg-type]
        return cls(
            net,
            out_ids,
            cat,
            model,
            config,
            g,
            sources,
            context=context,
            context_alpha=context_alpha,
        )

    def initial_state(self) -> MonitorState:
        """Start in the task's start formation (no contact)."""
        return MonitorState(current=NO_CONTACT_ID)

    def predict(self, poses: np.ndarray, forces: np.ndarray, *, series: bool = False) -> list[str]:
        """The winning formation of each sample, no hysteresis.

        Parameters
        ----------
        poses
            Shape (n, 4).
        forces
            Shape (n, n_forces), N (x, y per load cell).
        series
            The samples are consecutive (a recording): each one's temporal context is the
            sample before it; otherwise each sample is read on its own (no change).
        """
        k = self.net.predict(self._transform(poses, forces, series))
        return [self.ids[int(i)] for i in k]

    def probabilities(
        self, poses: np.ndarray, forces: np.ndarray, *, series: bool = False
    ) -> np.ndarray:
        """Softmax over :attr:`ids` of each sample, shape (n, len(ids)); see :meth:`predict`."""
        return self.net.probabilities(self._transform(poses, forces, series))

    def _transform(self, poses: np.ndarray, forces: np.ndarray, series: bool) -> np.ndarray:
        q = np.asarray(poses, dtype=float).reshape(-1, 4)
        f = np.asarray(forces, dtype=float).reshape(-1, self.features.n_forces)
        if not series:
            return self.features.transform(q, f)
        alpha = self.context_alpha
        return self.features.transform(
            q, f, context_reference(q, alpha), context_reference(f, alpha)
        )

    def best(self, pose: np.ndarray, forces: np.ndarray) -> str:
        """The winning formation of one sample read on its own (shapes (4,) and (n_forces,))."""
        return self.ids[
            int(np.argmax(self.net.logits_one(self.features.features_one(pose, forces))))
        ]

    def _allowed_nodes(self, current: str) -> np.ndarray:
        """Output nodes of ``current`` and its neighbours (all nodes for an unknown one)."""
        nodes = self._allowed.get(current)
        if nodes is None:
            keep = {current, *self._neighbours.get(current, ())}
            nodes = np.array([k for k, fid in enumerate(self.ids) if fid in keep], dtype=int)
            if current not in self._index or nodes.size == 0:
                nodes = np.arange(len(self.ids))
            self._allowed[current] = nodes
        return nodes

    def vote(
        self,
        current: str,
        pose: np.ndarray,
        forces: np.ndarray,
        previous: tuple[float, ...] = (),
    ) -> tuple[str, float]:
        """The formation one sample votes for: the winner, if it beats ``current`` by margin.

        Returns the formation and the winner's probability margin over ``current`` (0 when
        it is ``current``; 1 when ``current`` is not an output of the net).

        Parameters
        ----------
        current
            The recognised formation.
        pose, forces
            The sample (shapes (4,), N (n_forces,): x, y per load cell).
        previous
            The previous sample's pose and forces (4 + n_forces values, the spindle's 8)
            for the temporal context, or
            ``()`` for none.
        """
        if len(previous) == self._m:
            x = self.features.features_one(pose, forces, previous[:4], previous[4:])
        else:
            x = self.features.features_one(pose, forces)
        logits = self.net.logits_one(x)
        c = self._index.get(current)
        if self.config.neighbours_only:
            nodes = self._allowed_nodes(current)
            sub = logits[nodes]
            k = int(nodes[sub.argmax()])
        else:
            sub = logits
            k = int(logits.argmax())
        if c is None:
            return self.ids[k], 1.0
        if k == c:
            return current, 0.0
        # p_k - p_c with the softmax over the same nodes, relative to the winner's logit.
        lk = float(logits[k])
        gap = (1.0 - math.exp(float(logits[c]) - lk)) / float(np.exp(sub - lk).sum())
        if gap < self.config.margin:
            return current, 0.0
        return self.ids[k], gap

    def step(
        self, state: MonitorState, t: float, pose: np.ndarray, forces: np.ndarray
    ) -> MonitorState:
        """One sample; see :class:`~hds_pbd.contact.monitor_api.ContactMonitor`.

        ``state.filtered`` keeps the next sample's temporal context reference
        (``4 + n_forces`` values, the spindle's 8: the sample's pose and forces, or their
        exponential average, see :func:`context_reference`). ``state.evidence`` counts the
        candidate's consecutive sure wins (see :class:`LearnedMonitorConfig`).

        The step is pure: the returned state is a new value and ``state`` is left as it
        was. The monitor keeps only constants made once (the net's folded first layer,
        the feature map's coefficients and bounds, the neighbours), never a buffer that a
        step writes into, so that one monitor may step several series at once (a replay
        beside a simulation) and a state may be kept and stepped again; the few small
        arrays of a sample are allocated afresh (what that costs is measured in
        ``docs/results/monitor.md``).
        """
        # ``tolist`` gives the values as Python floats at once (``float`` of each
        # element, one by one, costs more than the rest of the bookkeeping).
        q = pose.tolist() if isinstance(pose, np.ndarray) else pose
        f = forces.tolist() if isinstance(forces, np.ndarray) else forces
        sample = tuple(map(float, [*q, *f]))
        current, reference = state.current, state.filtered
        best, gap = self.vote(current, sample[:4], sample[4:], reference)
        # The next sample's reference: this sample, or the running average with it.
        filtered, alpha = sample, self.context_alpha
        if alpha != 1.0 and len(reference) == self._m:
            keep = 1.0 - alpha
            filtered = tuple([keep * r + alpha * v for r, v in zip(reference, sample)])
        if best == current:
            return MonitorState(current, "", 0, state.since, filtered, t)
        config = self.config
        same = best == state.candidate
        count = state.count + 1 if same else 1
        sure = gap >= config.sure_margin
        sure_count = (state.evidence + 1.0 if same else 1.0) if sure else 0.0
        factor = 1 if best in self._neighbours.get(current, ()) else 2
        if count >= config.confirm * factor or (
            config.sure_confirm >= 1 and sure_count >= config.sure_confirm * factor
        ):
            return MonitorState(best, "", 0, t, filtered, t)
        return MonitorState(current, best, count, state.since, filtered, t, sure_count)

    # --- persistence ---------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the monitor to an ``.npz`` file.

        Arrays: ``format_version`` (:data:`FORMAT_VERSION`), ``ids`` (output formation ids,
        text), ``n_layers``, ``w0, b0, w1, b1, ...`` (float32 layer weights and biases),
        ``mean`` and ``scale`` (input standardisation), ``pose_std`` (4,) and ``force_std``
        (the noise it was trained for: m, m, rad, m; N), ``context`` (whether the
        features hold the temporal context), ``context_alpha`` (its reference, see
        :func:`context_reference`), ``confirm``, ``margin``, ``neighbours_only``,
        ``sure_confirm``, ``sure_margin``, ``sources`` (text) and ``task`` (the task model's
        name, whose geometry the features are made of).
        """
        arrays: dict[str, np.ndarray] = {
            "format_version": np.array(FORMAT_VERSION),
            "ids": np.array(self.ids, dtype=str),
            "n_layers": np.array(len(self.net.weights)),
            "mean": self.net.mean,
            "scale": self.net.scale,
            "pose_std": np.array(self.noise.pose_std, dtype=float),
            "force_std": np.array(self.noise.force_std, dtype=float),
            "confirm": np.array(self.config.confirm),
            "margin": np.array(self.config.margin, dtype=float),
            "neighbours_only": np.array(bool(self.config.neighbours_only)),
            "sure_confirm": np.array(int(self.config.sure_confirm)),
            "sure_margin": np.array(float(self.config.sure_margin)),
            "context": np.array(bool(self.features.context)),
            "context_alpha": np.array(float(self.context_alpha)),
            "sources": np.array(self.sources, dtype=str),
            "task": np.array(self.geometry.task.name, dtype=str),
        }
        for k, (w, b) in enumerate(zip(self.net.weights, self.net.biases)):
            arrays[f"w{k}"] = w.astype(np.float32)
            arrays[f"b{k}"] = b.astype(np.float32)
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)
