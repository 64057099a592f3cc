"""Planning: A* search (the push planner's graph search)."""

from lfd.plan.astar import SearchResult, astar

__all__ = ["SearchResult", "astar"]
