"""The Event Path Planner: the least-cost event path from any state to the goal.

:class:`Planner` computes, once per cost graph, the least cost-to-go of every state by a
single Dijkstra search from the goal over the reversed graph (``scipy.sparse.csgraph``).
A plan from any state is then a walk along the stored successors, so replanning from an
unexpected state costs microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra


class NoPathError(LookupError):
    """No event path leads from a state to the goal."""

    def __init__(self, source: str, goal: str, reason: str = "") -> None:
        self.source = source
        self.goal = goal
        text = f"no event path from state {source!r} to the goal {goal!r}"
        super().__init__(text + (f": {reason}" if reason else ""))


@dataclass(frozen=True)
class EventCost:
    """One event of a plan and what it costs.

    Attributes
    ----------
    source, target
        Prior and next state.
    cost
        Its weighted cost (W_u included for an undemonstrated event).
    demonstrated
        Whether the event occurs in the demonstrations.
    N
        Times demonstrated.
    terms
        The cost model's terms, unweighted (e.g. ``{"Ct": .., "Cr": .., "Ce": .., "Cn": ..}``).
    """

    source: str
    target: str
    cost: float
    demonstrated: bool = True
    N: int = 0
    terms: Mapping[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``from, to, demonstrated, N, cost`` and each term."""
        out: dict[str, Any] = {
            "from": self.source,
            "to": self.target,
            "demonstrated": self.demonstrated,
            "N": self.N,
            "cost": self.cost,
        }
        out.update({k: _finite_or_none(v) for k, v in self.terms.items()})
        return out


@dataclass(frozen=True)
class Plan:
    """A least-cost event path.

    Attributes
    ----------
    path
        States from the start state to the goal; shape (n_events + 1,).
    cost
        Sum of the events' costs.
    events
        Per-event breakdown; shape (n_events,).
    """

    path: tuple[str, ...]
    cost: float
    events: tuple[EventCost, ...] = ()

    @property
    def next_state(self) -> str | None:
        """The state the next event should reach (``None`` at the goal)."""
        return self.path[1] if len(self.path) > 1 else None

    def as_text(self) -> str:
        """``2-21-27-8-54-47-1``."""
        return "-".join(self.path)


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Planner:
    """Least-cost event paths to one goal on a cost graph.

    Parameters
    ----------
    graph
        Directed graph of states; each edge has a non-negative ``cost`` (other edge
        attributes, ``demonstrated``, ``N`` and the cost terms, are reported in plans).
    goal
        The goal state.
    terms
        Names of the edge attributes to report as cost terms (e.g. ``("Ct", "Cr", "Ce", "Cn")``).
    weight
        The edge attribute holding the cost.

    Raises
    ------
    KeyError
        If ``goal`` is not a node of ``graph``.
    ValueError
        On a negative or non-finite cost.
    """

    def __init__(
        self, graph: nx.DiGraph, goal: Hashable, terms: Sequence[str] = (), weight: str = "cost"
    ) -> None:
        if goal not in graph:
            raise KeyError(f"goal {goal!r} is not a state of the graph")
        nodes = list(graph.nodes)
        index = {n: i for i, n in enumerate(nodes)}
        edges = list(graph.edges(data=weight))
        src = np.array([index[a] for a, _, _ in edges], dtype=np.int64)
        dst = np.array([index[b] for _, b, _ in edges], dtype=np.int64)
        cost = np.array([c for _, _, c in edges], dtype=float)
        self._graph = graph
        self._terms = tuple(terms)
        self._weight = weight
        # A DiGraph has no parallel edges: nothing to merge.
        self._init_arrays(nodes, index, src, dst, cost, index[goal], merge_parallel=False)

    @classmethod
    def from_arrays(
        cls, n_states: int, source: np.ndarray, target: np.ndarray, cost: np.ndarray, goal: int
    ) -> Planner:
        """A planner over integer states ``0..n_states-1`` from edge arrays, shape (m,).

        For large synthetic graphs; plans are then paths of integers.
        """
        self = cls.__new__(cls)
        self._graph = None
        self._terms = ()
        self._weight = "cost"
        nodes = list(range(n_states))
        self._init_arrays(
            nodes,
            None,
            np.asarray(source),
            np.asarray(target),
            np.asarray(cost, dtype=float),
            int(goal),
        )
        return self

    def _init_arrays(
        self,
        nodes: list,
        index: dict | None,
        src: np.ndarray,
        dst: np.ndarray,
        cost: np.ndarray,
        goal: int,
        merge_parallel: bool = True,
    ) -> None:
        if cost.size and (not np.all(np.isfinite(cost)) or np.any(cost < 0)):
            k = int(np.flatnonzero(~np.isfinite(cost) | (cost < 0))[0])
            raise ValueError(
                f"event {nodes[src[k]]!r}->{nodes[dst[k]]!r} has cost "
                f"{float(cost[k])!r}; costs must be finite and >= 0"
            )
        n = len(nodes)
        self._nodes = nodes
        self._index = index
        self._goal = goal
        if cost.size == 0:
            self._dist = np.full(n, np.inf)
            self._dist[goal] = 0.0
            self._next = np.full(n, -9999, dtype=np.int64)
            return
        if merge_parallel:  # keep the cheapest of parallel edges (CSR would add them up)
            order = np.lexsort((cost, dst, src))
            src, dst, cost = src[order], dst[order], cost[order]
            first = np.ones(src.size, dtype=bool)
            first[1:] = (src[1:] != src[:-1]) | (dst[1:] != dst[:-1])
            src, dst, cost = src[first], dst[first], cost[first]
        # Search the reversed graph from the goal: the cost-to-go of every state at once.
        reverse = sp.csr_array((cost, (dst, src)), shape=(n, n))
        dist, pred = dijkstra(reverse, directed=True, indices=goal, return_predecessors=True)
        self._dist = dist
        self._next = pred.astype(np.int64)  # successor towards the goal in the forward graph

    @property
    def goal(self) -> Any:
        """The goal state."""
        return self._nodes[self._goal]

    def _i(self, state: Hashable) -> int:
        if self._index is None:
            i = int(state)  # type: ignore[arg-type]
            if not 0 <= i < len(self._nodes):
                raise KeyError(f"state {state!r} is not in the graph")
            return i
        try:
            return self._index[state]
        except KeyError:
            raise KeyError(f"state {state!r} is not a state of the graph") from None

    def cost_to_go(self, state: Hashable) -> float:
        """Least cost from ``state`` to the goal (``inf`` where the goal is unreachable)."""
        return float(self._dist[self._i(state)])

    def reachable(self, state: Hashable) -> bool:
        """Whether an event path leads from ``state`` to the goal."""
        return math.isfinite(self.cost_to_go(state))

    def with_factors(self, factors: Mapping[tuple[Hashable, Hashable], float]) -> Planner:
        """A planner over the same graph with the cost of some events multiplied.

        For replanning around events that failed in execution: ``{(a, b): 4.0}`` makes
        ``a -> b`` four times as costly. Events not in the graph are ignored.

        Raises
        ------
        ValueError
            For a planner made :meth:`from_arrays` (no graph), or a factor < 0.
        """
        if self._graph is None:
            raise ValueError("with_factors needs a planner built from a graph")
        graph = self._graph.copy()
        for (a, b), factor in factors.items():
            if not factor >= 0:
                raise ValueError(f"factor for {a!r}->{b!r} must be >= 0, got {factor!r}")
            if graph.has_edge(a, b):
                graph[a][b][self._weight] = graph[a][b][self._weight] * float(factor)
        return Planner(graph, self._nodes[self._goal], self._terms, self._weight)

    def plan(self, state: Hashable) -> Plan:
        """The least-cost event path from ``state`` to the goal.

        Raises
        ------
        KeyError
            If ``state`` is not in the graph.
        NoPathError
            If the goal cannot be reached from ``state``.
        """
        i = self._i(state)
        if not math.isfinite(self._dist[i]):
            raise NoPathError(str(state), str(self.goal))
        path = [i]
        while path[-1] != self._goal:
            path.append(int(self._next[path[-1]]))
        labels = tuple(self._nodes[k] for k in path)
        events = tuple(self._event(a, b) for a, b in zip(labels, labels[1:], strict=False))
        return Plan(path=labels, cost=float(self._dist[i]), events=events)

    def _event(self, a: Any, b: Any) -> EventCost:
        if self._graph is None:
            return EventCost(source=a, target=b, cost=math.nan)
        d = self._graph.edges[a, b]
        return EventCost(
            source=a,
            target=b,
            cost=float(d[self._weight]),
            demonstrated=bool(d.get("demonstrated", True)),
            N=int(d.get("N", 0)),
            terms={t: float(d[t]) for t in self._terms if t in d},
        )
