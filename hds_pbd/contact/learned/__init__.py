"""The learned Process Monitor: a multilayer perceptron over noise-scaled features (seed 001).

Seed 001 used a multilayer perceptron as its Process Monitor, trained on labelled position
and force signals by backpropagation, the active output node naming the contact state. This
package is that monitor in plain numpy:

- **Features** (:class:`FeatureMap`) of one sample, every one scaled by the expected sensor
  noise so that a net trained at one noise level reads another sensibly: for each contact
  primitive its signed distance and its contact point's distance from the nearer end of
  the edge (both clipped, in position standard deviations; both linear in 24 features of
  the pose, so one product gives them); for each load cell of the task (the spindle's two
  supports, the peg's block) the force components in the sensor's and in the part's frame,
  direction and magnitude; the pose; and, as temporal
  context, the change of the pose and of the forces since the previous sample (or, with
  ``context_alpha`` < 1, from an exponential average of the samples before:
  :func:`context_reference`).
- **Net** (:class:`MLP`): ReLU hidden layers, softmax over the catalogue's formation ids,
  trained with Adam on minibatches (:func:`train_mlp`, optionally weighted per sample),
  seeded and deterministic; one sample costs one product per layer
  (:meth:`MLP.logits_one`).
- **Training data** (:func:`synthetic_training_set`): labelled samples spread over every
  formation: poses projected onto its primitives from jittered witnesses (and sunk into
  them by up to 1 mm, as compliant contact does), labelled by the ground-truth labeller,
  forces drawn inside the friction cones of its primitives (0.5-8 N per contact, none on
  an untouched load cell), then sensor noise (the previous sample: another noise draw).
  Recorded or simulated demonstrations with a ``truth`` column join the set through
  :func:`recording_training_set`, with augmented copies (fresh sensor noise about the
  recorded true pose, support calibration offsets).
- **Monitor** (:class:`LearnedMonitor`): the
  :class:`~hds_pbd.contact.monitor_api.ContactMonitor` protocol with the geometric monitor's
  hysteresis (a new formation is accepted after ``confirm`` consecutive wins, twice as many
  when it is not a neighbour of the current one in the catalogue's events); a sample is a
  win only when the new formation's probability beats the current one's by ``margin``, so
  that formations the signals hardly tell apart do not chatter; optionally sooner after
  ``sure_confirm`` clear wins, and optionally only among the current formation's
  neighbours (:class:`LearnedMonitorConfig`). Weights are saved and loaded as ``.npz``
  (:meth:`LearnedMonitor.save`, :func:`load_learned_monitor`); the package ships
  ``data/spindle/learned_monitor.npz``, written by ``scripts/train_learned_monitor.py``.
"""

from __future__ import annotations

from hds_pbd.contact.learned.features import FeatureMap, context_reference
from hds_pbd.contact.learned.mlp import MLP, train_mlp
from hds_pbd.contact.learned.monitor import FORMAT_VERSION, LearnedMonitor, LearnedMonitorConfig
from hds_pbd.contact.learned.training import (
    LabelledSamples,
    contact_forces,
    recording_training_set,
    synthetic_training_set,
)
from hds_pbd.contact.learned.weights import (
    WEIGHTS_NAME,
    default_weights_path,
    load_learned_monitor,
)

__all__ = [
    "FORMAT_VERSION",
    "MLP",
    "WEIGHTS_NAME",
    "FeatureMap",
    "LabelledSamples",
    "LearnedMonitor",
    "LearnedMonitorConfig",
    "contact_forces",
    "context_reference",
    "default_weights_path",
    "load_learned_monitor",
    "recording_training_set",
    "synthetic_training_set",
    "train_mlp",
]
