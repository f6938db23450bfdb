"""Why a disposition selected its path: the strategies it uses and the cost terms that decided.

Plain Python over the planner's inputs (no Drake):

- :func:`strategies_of` names a path's head and body insertion strategies by matching it
  against the demonstrations': the head is the strategy of the demonstrations sharing the
  longest beginning with the path, the body that of those sharing the longest end.
- :func:`deciding_terms` compares a disposition's path with the paths it did not take (the
  best path by its stressed term alone, and the other dispositions' paths), term by term:
  the weighted difference of each cost term summed along the two paths, so that the term
  that outweighed the others is named with its numbers, and by how much the chosen path
  won in all (near ties are worth knowing: they turn on small changes of the readings).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from hds_pbd.costs import (
    DISPOSITIONS,
    TERM_WEIGHT,
    CostModel,
    Weights,
    plan_from_demonstrations,
    task_graph,
)
from hds_pbd.demos import Demonstrations
from hds_pbd.planner import NoPathError
from hds_pbd.task import TaskModel

#: The weight each named disposition stresses (``even`` stresses none).
STRESSED = {"time": "t", "reliability": "r", "effort": "e", "demonstrations": "n"}


def _common_prefix(a: Sequence[str], b: Sequence[str]) -> int:
    n = 0
    for x, y in zip(a, b):
        if x != y:
            break
        n += 1
    return n


def _strategy_part(strategy: str, part: str) -> str:
    """``"guided"`` from ``("head=guided,body=push-forward", "head")``; a strategy named
    whole (another task's sketch: ``"straight-in"``) is its own head and body."""
    if "=" not in strategy:
        return strategy.strip() or "?"
    for item in strategy.split(","):
        key, _, value = item.partition("=")
        if key.strip() == part:
            return value.strip()
    return "?"


def strategies_of(
    path: Sequence[str], demonstrated: Mapping[str, tuple[Sequence[str], str]]
) -> tuple[str, str]:
    """The head and body strategies a state path uses, named from the demonstrations.

    Parameters
    ----------
    path
        The state path, start to goal.
    demonstrated
        Demonstration name -> (its recognised state path, its strategy
        ``"head=...,body=..."``).

    Returns
    -------
    head, body
        Each the strategy (``"guided"``) of the demonstrations whose path shares the longest
        beginning (head) or end (body) with ``path``; several, joined by ``" or "``, when
        demonstrations of different strategies share it equally; ``"?"`` when none shares
        more than the start (or the goal).
    """
    names = []
    for part, key in (("head", lambda p: _common_prefix(path, p)),
                      ("body", lambda p: _common_prefix(path[::-1], p[::-1]))):  # fmt: skip
        scored = [(key(list(p)), _strategy_part(s, part)) for p, s in demonstrated.values()]
        best = max((n for n, _ in scored), default=0)
        if best <= 1:
            names.append("?")
            continue
        found = list(dict.fromkeys(name for n, name in scored if n == best))
        names.append(" or ".join(found))
    return names[0], names[1]


@dataclass(frozen=True)
class Comparison:
    """A disposition's path against one it did not take.

    Attributes
    ----------
    other
        The path not taken (``"2-12-...-1"``).
    why
        What that path is (``"best by Ct alone"``, ``"reliability's path"``).
    advantage
        Cost term -> its weight times (its sum along ``other`` minus along the chosen path):
        positive where the chosen path is better in that term.
    margin
        The whole cost of ``other`` minus the chosen path's (> 0: by how much the chosen
        path won; W_u included on undemonstrated events).
    cost
        The chosen path's whole cost (``margin`` as a share of it says how near a tie it
        was: a small change to a demonstration's reading can turn a narrow one).
    """

    other: str
    why: str
    advantage: dict[str, float]
    margin: float = math.nan
    cost: float = math.nan

    @property
    def decisive(self) -> str:
        """The term in which the chosen path gains the most."""
        return max(self.advantage, key=lambda k: self.advantage[k])

    def as_text(self) -> str:
        """``over 2-..-1 (why): Cr +12.3 decided (Ct -5.1, Ce +1, Cn +0), won by 8.2 (1.5 %)``
        (the share of the chosen path's cost)."""
        rest = ", ".join(f"{k} {v:+.3g}" for k, v in self.advantage.items() if k != self.decisive)
        text = (
            f"over {self.other} ({self.why}): {self.decisive} "
            f"{self.advantage[self.decisive]:+.3g} decided ({rest})"
        )
        if math.isfinite(self.margin) and math.isfinite(self.cost) and self.cost > 0:
            share = 100 * self.margin / self.cost
            shown = f"{share:.0f}" if abs(share) >= 10 else f"{share:.2g}"
            text += f", won by {self.margin:.3g} ({shown} %)"
        return text


def _term_sums(db_rows: dict, path: Sequence[str], terms: Sequence[str]) -> dict[str, float]:
    sums = dict.fromkeys(terms, 0.0)
    for a, b in zip(path[:-1], path[1:]):
        row = db_rows[(a, b)]
        for t in terms:
            sums[t] += float(row[t])
    return sums


def deciding_terms(
    task: TaskModel,
    demos: Demonstrations,
    model: CostModel | str,
    name: str,
    others: Mapping[str, str] | None = None,
    weights: Weights | None = None,
) -> tuple[str, list[Comparison]]:
    """A disposition's path and how it compares with the paths it did not take.

    Parameters
    ----------
    task, demos, model
        The planner's inputs.
    name
        A named disposition (:data:`hds_pbd.costs.DISPOSITIONS`).
    others
        Other dispositions' paths (name -> ``"2-..-1"``) to compare with too.
    weights
        The disposition's weights (default: ``DISPOSITIONS[name]``, exploration off).

    Returns
    -------
    path, comparisons
        The selected path as text and one :class:`Comparison` per distinct path not taken:
        first the best path by the stressed term alone (for a disposition that stresses
        one), then the others' paths.
    """
    model = CostModel.parse(model)
    weights = weights or DISPOSITIONS[name]
    graph = task_graph(task, demos)
    planner, db = plan_from_demonstrations(task, demos, weights, model, graph=graph)
    chosen = planner.plan(task.start).path
    rows = {(r["from"], r["to"]): r for r in db.to_dict("records")}
    w = weights.as_dict()
    candidates: list[tuple[tuple[str, ...], str]] = []
    key = STRESSED.get(name)
    if key is not None:
        alone = Weights(**{key: 1.0}, u=weights.u)
        try:
            best, _ = plan_from_demonstrations(task, demos, alone, model, graph=graph)
            term = next(t for t in model.terms if TERM_WEIGHT[t] == key)
            candidates.append((best.plan(task.start).path, f"best by {term} alone"))
        except NoPathError:
            pass
    for other_name, text in (others or {}).items():
        if other_name != name:
            candidates.append((tuple(text.split("-")), f"{other_name}'s path"))
    out: list[Comparison] = []
    seen = {chosen}
    summed = (*model.terms, "cost")  # the terms, and the whole weighted cost
    mine = _term_sums(rows, chosen, summed)
    for path, why in candidates:
        if path in seen or any((a, b) not in rows for a, b in zip(path[:-1], path[1:])):
            continue
        seen.add(path)
        theirs = _term_sums(rows, path, summed)
        advantage = {t: w[TERM_WEIGHT[t]] * (theirs[t] - mine[t]) for t in model.terms}
        margin = theirs["cost"] - mine["cost"]
        out.append(Comparison("-".join(path), why, advantage, margin, mine["cost"]))
    return "-".join(chosen), out
