"""The learned monitor's net: a multilayer perceptron in plain numpy, trained with Adam."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class MLP:
    """A multilayer perceptron: ReLU hidden layers, softmax output.

    Attributes
    ----------
    weights
        Layer weight matrices, shapes (n_in, h1), (h1, h2), ..., (h_last, n_classes), float32.
    biases
        Layer biases, shapes (h1,), ..., (n_classes,), float32.
    mean, scale
        Input standardisation: ``(x - mean) / scale``, shape (n_in,) each.
    """

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    mean: np.ndarray
    scale: np.ndarray

    @classmethod
    def initialise(
        cls, sizes: Sequence[int], mean: np.ndarray, scale: np.ndarray, rng: np.random.Generator
    ) -> MLP:
        """He-initialised weights for layer sizes ``(n_in, h1, ..., n_classes)``."""
        weights, biases = [], []
        for a, b in zip(sizes[:-1], sizes[1:]):
            weights.append((rng.standard_normal((a, b)) * math.sqrt(2.0 / a)).astype(np.float32))
            biases.append(np.zeros(b, dtype=np.float32))
        return cls(weights, biases, mean.astype(np.float32), scale.astype(np.float32))

    @property
    def n_parameters(self) -> int:
        """Number of trainable numbers."""
        return sum(w.size + b.size for w, b in zip(self.weights, self.biases))

    def logits(self, x: np.ndarray) -> np.ndarray:
        """Output logits of features ``x``, shape (n, n_in) -> (n, n_classes)."""
        h = (np.asarray(x, dtype=np.float32) - self.mean) / self.scale
        last = len(self.weights) - 1
        for k, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w + b
            if k < last:
                h = np.maximum(h, 0.0)
        return h

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        """Softmax over the classes, shape (n, n_classes)."""
        z = self.logits(x)
        z = z - z.max(-1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(-1, keepdims=True)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Class index of each row of ``x``, shape (n,)."""
        return np.argmax(self.logits(x), axis=-1)

    def logits_one(self, x: np.ndarray) -> np.ndarray:
        """:meth:`logits` of one feature vector (shape (n_in,)), shape (n_classes,).

        The per-sample path: the input standardisation is folded into the first layer
        (computed once, on the first call), so that a sample costs one product per layer.
        Equal to :meth:`logits` up to float32 rounding.
        """
        folded = self.__dict__.get("_folded")
        if folded is None:
            folded = self._fold()
        # ``ndarray.dot`` is the same product as ``@`` (one float32 gemv, the same bits)
        # with less dispatch; the ReLU's zero is an array, not a Python float to convert.
        *hidden, (w_out, b_out) = folded
        h = x
        for w, b in hidden:
            h = h.dot(w)
            h += b
            np.maximum(h, _ZERO, out=h)
        h = h.dot(w_out)
        h += b_out
        return h

    def _fold(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The layers with the input standardisation folded into the first (kept)."""
        w0 = (self.weights[0] / self.scale[:, None]).astype(np.float32)
        b0 = (self.biases[0] - (self.mean / self.scale) @ self.weights[0]).astype(np.float32)
        folded = [(w0, b0), *zip(self.weights[1:], self.biases[1:])]
        self.__dict__["_folded"] = folded
        return folded


_ZERO = np.zeros((), dtype=np.float32)
"""The ReLU's floor, a float32 array (read-only)."""
_ZERO.flags.writeable = False


def train_mlp(
    x: np.ndarray,
    y: np.ndarray,
    n_classes: int,
    *,
    hidden: Sequence[int] = (128, 96),
    epochs: int = 40,
    batch: int = 256,
    learning_rate: float = 2e-3,
    weight_decay: float = 1e-5,
    seed: int = 0,
    sample_weight: np.ndarray | None = None,
    progress: Callable[[str], None] | None = None,
) -> MLP:
    """Train an :class:`MLP` by cross-entropy with Adam on minibatches.

    Deterministic for a given ``seed`` and data. The learning rate falls along a cosine from
    ``learning_rate`` to a tenth of it.

    Parameters
    ----------
    x
        Features, shape (n, n_in).
    y
        Class indices in ``[0, n_classes)``, shape (n,).
    hidden
        Hidden layer widths.
    epochs, batch
        Passes over the data and minibatch size.
    learning_rate, weight_decay
        Adam step size and L2 weight penalty.
    seed
        Seeds the initial weights and the minibatch order.
    sample_weight
        Weight of each sample in the loss, shape (n,) (default: all 1); rescaled to mean 1.
    progress
        Called with a line per few epochs (loss and training accuracy).
    """
    x = np.asarray(x, dtype=np.float32)
    y = np.asarray(y, dtype=int)
    if sample_weight is None:
        sw = np.ones(len(y), dtype=np.float32)
    else:
        sw = np.asarray(sample_weight, dtype=np.float32).reshape(len(y))
        if not (np.all(np.isfinite(sw)) and np.all(sw >= 0) and sw.sum() > 0):
            raise ValueError("sample weights must be finite, >= 0 and not all 0")
        sw = sw * (len(sw) / sw.sum())
    rng = np.random.default_rng(seed)
    mean = x.mean(0)
    scale = np.maximum(x.std(0), 1e-3)
    net = MLP.initialise([x.shape[1], *hidden, n_classes], mean, scale, rng)
    params = [*net.weights, *net.biases]
    m1 = [np.zeros_like(p) for p in params]
    m2 = [np.zeros_like(p) for p in params]
    b1, b2, eps = 0.9, 0.999, 1e-8
    step = 0
    n = x.shape[0]
    steps_total = epochs * max(1, math.ceil(n / batch))
    xs = (x - net.mean) / net.scale
    n_layers = len(net.weights)
    for epoch in range(epochs):
        order = rng.permutation(n)
        loss_sum, correct = 0.0, 0
        for start in range(0, n, batch):
            idx = order[start : start + batch]
            xb, yb = xs[idx], y[idx]
            acts = [xb]
            h = xb
            for k in range(n_layers):
                h = h @ net.weights[k] + net.biases[k]
                if k < n_layers - 1:
                    h = np.maximum(h, 0.0)
                acts.append(h)
            z = h - h.max(-1, keepdims=True)
            p = np.exp(z)
            p /= p.sum(-1, keepdims=True)
            rows = np.arange(len(idx))
            wb = sw[idx]
            loss_sum += float(-(wb * np.log(p[rows, yb] + 1e-12)).sum())
            correct += int((p.argmax(-1) == yb).sum())
            grad = p
            grad[rows, yb] -= 1.0
            grad *= (wb / len(idx))[:, None]
            gw: list[np.ndarray] = [np.empty(0)] * n_layers
            gb: list[np.ndarray] = [np.empty(0)] * n_layers
            for k in range(n_layers - 1, -1, -1):
                gw[k] = acts[k].T @ grad + weight_decay * net.weights[k]
                gb[k] = grad.sum(0)
                if k > 0:
                    grad = (grad @ net.weights[k].T) * (acts[k] > 0)
            step += 1
            lr = learning_rate * (0.55 + 0.45 * math.cos(math.pi * step / steps_total))
            c1, c2 = 1 - b1**step, 1 - b2**step
            for i, gr in enumerate([*gw, *gb]):
                m1[i] = b1 * m1[i] + (1 - b1) * gr
                m2[i] = b2 * m2[i] + (1 - b2) * gr * gr
                params[i] -= (lr * (m1[i] / c1) / (np.sqrt(m2[i] / c2) + eps)).astype(np.float32)
        if progress and (epoch % 5 == 4 or epoch == epochs - 1):
            progress(
                f"epoch {epoch + 1}/{epochs}: loss {loss_sum / n:.4f}, train acc {correct / n:.4f}"
            )
    return net
