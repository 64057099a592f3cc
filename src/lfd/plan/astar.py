"""A* search over an implicit graph (pure Python/numpy; no MuJoCo).

The push planner builds its graph of reachable object positions elsewhere (build) and searches it
here (solve): nodes are any hashable states, ``neighbours(state)`` yields ``(next_state, action,
cost)`` and ``heuristic(state)`` is an admissible estimate of the remaining cost (e.g. straight-line
distance / longest single push, for the fewest pushes).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from lfd.errors import InvalidInputError

State = TypeVar("State", bound=Hashable)


@dataclass(frozen=True)
class SearchResult(Generic[State]):
    """Outcome of a search: the states from start to goal, the actions between them and the cost."""

    success: bool
    states: tuple[State, ...]
    actions: tuple[Any, ...]
    cost: float
    expanded: int
    reason: str = ""


@dataclass(order=True)
class _Entry:
    priority: float
    tie: int
    state: Any = field(compare=False)


def astar(
    start: State,
    is_goal: Callable[[State], bool],
    neighbours: Callable[[State], Iterable[tuple[State, Any, float]]],
    heuristic: Callable[[State], float] = lambda s: 0.0,
    *,
    max_expansions: int = 100_000,
) -> SearchResult[State]:
    """Least-cost path from ``start`` to a state satisfying ``is_goal``.

    Optimal when ``heuristic`` never overestimates (admissible) and edge costs are >= 0.
    Gives up (``success=False``) after ``max_expansions`` node expansions or when the frontier empties.
    """
    counter = itertools.count()
    frontier = [_Entry(heuristic(start), next(counter), start)]
    best_cost: dict[Hashable, float] = {start: 0.0}
    parent: dict[Hashable, tuple[Hashable, Any]] = {}
    closed: set[Hashable] = set()
    expanded = 0
    while frontier:
        entry = heapq.heappop(frontier)
        state = entry.state
        if state in closed:
            continue
        if is_goal(state):
            states, actions = [state], []
            while state in parent:
                state, action = parent[state]
                states.append(state)
                actions.append(action)
            return SearchResult(True, tuple(reversed(states)), tuple(reversed(actions)),
                                best_cost[entry.state], expanded)
        closed.add(state)
        expanded += 1
        if expanded > max_expansions:
            return SearchResult(False, (start,), (), float("inf"), expanded,
                                f"gave up after {max_expansions} expansions")
        g = best_cost[state]
        for nxt, action, cost in neighbours(state):
            if cost < 0:
                raise InvalidInputError(f"negative edge cost {cost} from {state!r}: A* needs costs >= 0")
            new_cost = g + cost
            if nxt not in closed and new_cost < best_cost.get(nxt, float("inf")):
                best_cost[nxt] = new_cost
                parent[nxt] = (state, action)
                heapq.heappush(frontier, _Entry(new_cost + heuristic(nxt), next(counter), nxt))
    return SearchResult(False, (start,), (), float("inf"), expanded, "goal unreachable from start")


__all__ = ["SearchResult", "astar"]
