"""The learned monitor's weights on disk: the shipped file, reading ``.npz`` weights
(:func:`load_learned_monitor`)."""

from __future__ import annotations

import math
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hds_pbd.contact.formations import (
    FormationCatalogue,
    load_spindle_catalogue,
    spindle_data_dir,
)
from hds_pbd.contact.geometry import TaskGeometry, spindle_task_model
from hds_pbd.contact.learned.features import FeatureMap
from hds_pbd.contact.learned.mlp import MLP
from hds_pbd.contact.learned.monitor import FORMAT_VERSION, LearnedMonitor, LearnedMonitorConfig
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.errors import InputError

WEIGHTS_NAME = "learned_monitor.npz"
"""The shipped weights for the demonstrations' sensors (200 Hz; 0.5 mm, 0.11°, 0.05 N)."""


def default_weights_path() -> Path:
    """The shipped weights, ``hds_pbd/data/spindle/learned_monitor.npz``."""
    return Path(spindle_data_dir()) / WEIGHTS_NAME


@dataclass(frozen=True)
class _Saved:
    """What a weights file holds besides the net (see :meth:`LearnedMonitor.save`)."""

    ids: tuple[str, ...]
    noise: NoiseModel
    config: LearnedMonitorConfig
    sources: tuple[str, ...]
    context: bool
    context_alpha: float
    task: str


def _read_weights(path: Path) -> tuple[MLP, _Saved]:
    """The net and what else a weights file holds (``context_alpha`` 1 and the spindle's
    task where the file has none).

    Errors name the file. A file that reads its sensors in blocks (a ``block_s`` other
    than 0) or takes their noise as features (``sensor`` on) is refused: the monitor reads
    every sample on its own, with the features of :class:`FeatureMap`.
    """
    if not path.is_file():
        raise InputError(
            "learned monitor weights not found (train them with scripts/train_learned_monitor.py)",
            source=str(path),
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            version = int(data["format_version"])
            if version != FORMAT_VERSION:
                raise InputError(
                    f"learned monitor weights have format {version}, expected {FORMAT_VERSION}",
                    source=str(path),
                )
            n_layers = int(data["n_layers"])
            weights = [np.array(data[f"w{k}"], dtype=np.float32) for k in range(n_layers)]
            biases = [np.array(data[f"b{k}"], dtype=np.float32) for k in range(n_layers)]
            ids = tuple(str(i) for i in data["ids"])
            mean = np.array(data["mean"], dtype=np.float32)
            scale = np.array(data["scale"], dtype=np.float32)
            pose_std = tuple(float(v) for v in data["pose_std"])
            force_std = float(data["force_std"])
            confirm = int(data["confirm"])
            margin = float(data["margin"]) if "margin" in data else 0.0
            neighbours_only = bool(data["neighbours_only"]) if "neighbours_only" in data else False
            context = bool(data["context"]) if "context" in data else False
            alpha = float(data["context_alpha"]) if "context_alpha" in data else 1.0
            block_s = float(data["block_s"]) if "block_s" in data else 0.0
            if block_s != 0.0:
                raise InputError(
                    "learned monitor weights read the sensors in blocks, which the monitor "
                    "does not (retrain them with scripts/train_learned_monitor.py)",
                    source=str(path),
                    field="block_s",
                    value=block_s,
                )
            if "sensor" in data and bool(data["sensor"]):
                raise InputError(
                    "learned monitor weights take the sensors' noise as features, which the "
                    "monitor does not (retrain them with scripts/train_learned_monitor.py)",
                    source=str(path),
                    field="sensor",
                    value=True,
                )
            sure_confirm = int(data["sure_confirm"]) if "sure_confirm" in data else 0
            sure_margin = float(data["sure_margin"]) if "sure_margin" in data else 0.9
            sources = tuple(str(s) for s in data["sources"]) if "sources" in data else ()
            task = str(data["task"]) if "task" in data else spindle_task_model().name
    except InputError:
        raise
    except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile) as e:
        raise InputError(
            f"learned monitor weights are corrupt ({type(e).__name__})", source=str(path)
        ) from None
    shapes_ok = (
        n_layers >= 1
        and all(w.ndim == 2 for w in weights)
        and all(b.shape == (w.shape[1],) for w, b in zip(weights, biases))
        and all(a.shape[1] == b.shape[0] for a, b in zip(weights[:-1], weights[1:]))
        and mean.shape == scale.shape == (weights[0].shape[0],)
        and weights[-1].shape[1] == len(ids)
        and len(pose_std) == 4
        and all(np.all(np.isfinite(a)) for a in [*weights, *biases, mean, scale])
        and np.all(scale > 0)
        and confirm >= 1
        and math.isfinite(margin)
        and sure_confirm >= 0
        and math.isfinite(sure_margin)
        and 0.0 < alpha <= 1.0
    )
    if not shapes_ok:
        raise InputError(
            "learned monitor weights are corrupt (inconsistent arrays)", source=str(path)
        )
    return MLP(weights, biases, mean, scale), _Saved(
        ids=ids,
        noise=NoiseModel(pose_std=pose_std, force_std=force_std),  # type: ignore[arg-type]
        config=LearnedMonitorConfig(
            confirm=confirm,
            margin=margin,
            neighbours_only=neighbours_only,
            sure_confirm=sure_confirm,
            sure_margin=sure_margin,
        ),
        sources=sources,
        context=context,
        context_alpha=alpha,
        task=task,
    )


def load_learned_monitor(
    noise: NoiseModel | Mapping[str, object] | None = None,
    path: str | Path | None = None,
    *,
    catalogue: FormationCatalogue | None = None,
    geometry: TaskGeometry | None = None,
    confirm: int | None = None,
    margin: float | None = None,
    neighbours_only: bool | None = None,
    rescale: bool = False,
) -> LearnedMonitor:
    """The learned monitor from saved weights (default: the shipped ones).

    Parameters
    ----------
    noise
        Expected sensor noise (default: the noise the net was trained with); kept as the
        monitor's ``noise``. The features stay scaled by the training noise unless
        ``rescale``: on the simulated demonstrations (recorded with less noise than the
        net was trained for) rescaling lowered the per-sample accuracy from about 0.97 to
        0.7-0.9.
    path
        The ``.npz`` file (default: :func:`default_weights_path`).
    catalogue
        The task's formations (default: the shipped spindle catalogue); every output id
        of the net must be one of its formations.
    geometry
        The task geometry (default: the spindle's): that of the task the weights were
        trained on (their ``task``; the spindle's for a file without one), whose
        primitives and load cells the features are made of.
    confirm
        Overrides the saved hysteresis length.
    margin
        Overrides the saved probability margin a new formation must win by.
    neighbours_only
        Overrides the saved restriction of the winners to the current formation's
        neighbours.
    rescale
        Scale the features by ``noise`` instead of the training noise.

    Raises
    ------
    InputError
        Naming the file when it is missing, corrupt, reads its sensors in blocks or takes
        their noise as features, or does not fit the catalogue or the feature map; for a
        geometry of another task than the one the weights were trained on.
    """
    p = Path(path) if path is not None else default_weights_path()
    g = geometry or TaskGeometry()
    if noise is not None and not isinstance(noise, NoiseModel):
        noise = NoiseModel.from_dict(noise)
    net, saved = _read_weights(p)
    if g.task.name != saved.task:
        raise InputError(
            f"the learned monitor's weights are trained on the {saved.task} task, not "
            f"{g.task.name!r}: train the task's own (hds-pbd task train-monitor DIR) or use "
            "the geometric monitor (--monitor geometric)",
            source=str(p),
            field="task",
            value=g.task.name,
        )
    cat = catalogue or load_spindle_catalogue()
    known = {f.id for f in cat.formations}
    missing = [i for i in saved.ids if i not in known]
    if missing:
        raise InputError(
            "learned monitor weights name formations the catalogue lacks (retrain them)",
            source=str(p),
            value=missing,
        )
    size = FeatureMap(g, saved.noise, saved.context).size
    if net.weights[0].shape[0] != size:
        raise InputError(
            f"learned monitor weights take {net.weights[0].shape[0]} features, "
            f"the feature map makes {size} (retrain them)",
            source=str(p),
        )
    tuned = saved.config
    config = LearnedMonitorConfig(
        confirm=tuned.confirm if confirm is None else int(confirm),
        margin=tuned.margin if margin is None else float(margin),
        neighbours_only=tuned.neighbours_only if neighbours_only is None else neighbours_only,
        sure_confirm=tuned.sure_confirm,
        sure_margin=tuned.sure_margin,
    )
    feature_noise = noise if (rescale and noise is not None) else saved.noise
    return LearnedMonitor(
        net,
        saved.ids,
        cat,
        noise or saved.noise,
        config,
        g,
        saved.sources,
        feature_noise=feature_noise,
        context=saved.context,
        context_alpha=saved.context_alpha,
    )
