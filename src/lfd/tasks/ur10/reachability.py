"""The study's push heat map (5.3.2): on a grid over the table, which of the 32 push directions the
UR-10 can execute (the whole push planned with :func:`lfd.tasks.ur10.push_primitive.plan_push`, from home,
as the collection and ``push-to`` plan it) and why the others cannot.

Grid: every ``step`` [m] over the table (inside the walls); pushes are planned at the points within
``PUSHABLE_RADIUS + radius_margin`` (default 0) of the table centre (the rest, beyond where any push is wanted,
is stored as not computed). The object is not in the scene while planning (planning does not look
at it; the approach dome is measured from the commanded position). Parallel workers (local processes
or Ray actors, :mod:`lfd.parallel`, each with its own cell) plan disjoint points; the result does not
depend on their number or the backend.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError
from lfd.io.reachability_map import ReachabilityMap, save_reachability
from lfd.parallel import BackendOptions, WorkerPool, WorkerSpec
from lfd.plan.push_graph import push_directions
from lfd.sim import ur10_scene
from lfd.tasks.ur10.cell import OBJECT_NAMES, PushCell, PushCellConfig
from lfd.tasks.ur10.push_primitive import SKIP_REASONS
from lfd.validation import check_choice

#: Code -> reason; 0 = the push can be executed.
REASONS = ("ok", *[r for r in SKIP_REASONS if r != "object_not_found"])


@dataclass(frozen=True)
class ReachabilityConfig:
    """Options of one map. Lengths [m]."""

    object: str
    step: float = 0.05
    workers: int = 1
    distance: float = 0.10
    n_directions: int = 32
    radius_margin: float = 0.0
    seed: int = 0

    def validate(self) -> ReachabilityConfig:
        check_choice(self.object, OBJECT_NAMES, "object")
        if not 0.01 <= self.step <= 0.5:
            raise InvalidInputError(f"step must be in [0.01, 0.5] m, got {self.step}")
        if not 0.0 < self.distance <= 0.2:
            raise InvalidInputError(f"distance must be in (0, 0.2] m, got {self.distance}")
        if self.workers < 1 or self.n_directions < 1:
            raise InvalidInputError(f"workers and n_directions: expected integers >= 1, got {self.workers}, "
                                    f"{self.n_directions}")
        return self


def grid(step: float) -> np.ndarray:
    """Grid coordinates (n,) [m, world]: multiples of ``step`` inside the walls."""
    n = int(np.floor(ur10_scene.WALL_INNER / step + 1e-9))
    return np.arange(-n, n + 1) * step


def planned_points(config: ReachabilityConfig) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """Grid ``x``, ``y`` and the (iy, ix) cells that are planned, in a fixed order."""
    g = grid(config.step)
    cells = [(iy, ix) for iy, yy in enumerate(g) for ix, xx in enumerate(g)
             if np.hypot(xx - ur10_scene.TABLE_CENTRE[0], yy - ur10_scene.TABLE_CENTRE[1])
             <= ur10_scene.PUSHABLE_RADIUS + config.radius_margin]
    return g, g, cells


class _Planner:
    """One process's push cell (arm and IK; tiny depth images, never used) planning pushes at grid points."""

    def __init__(self, config: ReachabilityConfig) -> None:
        self.config = config
        self.ctx = PushCell(PushCellConfig(config.object, "wood", depth_width=32, depth_height=24, track_width=32,
                                           track_height=24))
        # the object out of the way: planning must not depend on where it happens to be
        self.ctx.cell.set_object_pose(config.object, [*ur10_scene.PARKING[config.object], self.ctx.catalogue.rest_z])
        self.thetas = push_directions(config.n_directions)

    def codes(self, xy: tuple[float, float]) -> np.ndarray:
        from lfd.tasks.ur10.push_primitive import PushCommand, plan_push

        out = np.zeros(len(self.thetas), dtype=np.int8)
        target = np.array([xy[0], xy[1], self.ctx.catalogue.push_z])
        for k, th in enumerate(self.thetas):
            cmd = PushCommand(target, float(th), self.config.distance)
            plan = plan_push(self.ctx.arm, self.ctx.ik, cmd, q_start=self.ctx.home,
                             seeds=self.ctx.push_seeds(cmd.start))
            out[k] = 0 if plan.success else REASONS.index(plan.reason)
        return out

    def close(self) -> None:
        self.ctx.close()


def _plan_point(planner: _Planner, item: tuple[int, float, float]) -> Iterator[tuple[int, np.ndarray]]:
    """Worker task (:mod:`lfd.parallel`): the codes of grid point ``item = (i, x, y)``."""
    i, x, y = item
    yield i, planner.codes((x, y))


def compute_reachability(config: ReachabilityConfig, *, progress: Callable[[int, int], None] | None = None,
                         backend: str = "local", ray_address: str | None = None) -> ReachabilityMap:
    """Plan every direction at every grid point (see the module doc); ``progress(done, total)`` per point.
    ``backend``: local processes or Ray actors (:mod:`lfd.parallel`); the map does not depend on it."""
    config.validate()
    BackendOptions(backend, config.workers, ray_address).validate()
    xs, ys, cells = planned_points(config)
    thetas = push_directions(config.n_directions)
    code = np.full((len(ys), len(xs), len(thetas)), -1, dtype=np.int8)
    items = [(i, float(xs[ix]), float(ys[iy])) for i, (iy, ix) in enumerate(cells)]
    total = len(items)
    if progress:
        progress(0, total)
    # one _Planner (cell + IK) per worker, kept for all its points; local with 1 worker: in this process
    spec = WorkerSpec(setup=_Planner, work=_plan_point, arg=config, teardown=_Planner.close)
    with WorkerPool(spec, BackendOptions(backend, config.workers, ray_address)) as pool:
        for n, (_, (i, codes)) in enumerate(pool.imap(items), start=1):
            iy, ix = cells[i]
            code[iy, ix] = codes
            if progress:
                progress(n, total)
    meta = {"object": config.object, "step": config.step, "distance": config.distance, "seed": config.seed}
    return ReachabilityMap(xs, ys, thetas, code, REASONS, meta)


def region_mask(rmap: ReachabilityMap) -> np.ndarray:
    """(ny, nx) bool: grid points inside the pushable region."""
    xx, yy = np.meshgrid(rmap.x, rmap.y)
    pts = np.stack([xx.ravel(), yy.ravel()], axis=1)
    inside = np.array([ur10_scene.in_pushable_region(p) for p in pts])
    return inside.reshape(xx.shape)


def summarize_map(rmap: ReachabilityMap) -> dict[str, Any]:
    """Headline numbers of a map: shares of pushes and of points (overall and inside the pushable region)."""
    comp = rmap.computed
    ok = rmap.code == 0
    region = region_mask(rmap) & comp
    any_ok = ok.any(axis=2)
    return {
        "points_computed": int(comp.sum()),
        "directions": len(rmap.theta),
        "pushable_share": float(ok[comp].mean()) if comp.any() else float("nan"),
        "points_with_any": int((any_ok & comp).sum()),
        "region_points": int(region.sum()),
        "region_pushable_share": float(ok[region].mean()) if region.any() else float("nan"),
        "region_points_with_any_share": float(any_ok[region].mean()) if region.any() else float("nan"),
        "reasons": rmap.reason_counts(),
    }


def write_reachability(rmap: ReachabilityMap, config: ReachabilityConfig, out_dir: str | Path, *,
                       wall_s: float = float("nan")) -> tuple[dict[str, Path], dict[str, Any]]:
    """``reachability.h5``, ``reachability.png`` and ``metrics.json`` in ``out_dir``."""
    from lfd.io.metrics import write_metrics
    from lfd.viz.push_paths import plot_reachability

    out = Path(out_dir)
    metrics = {**summarize_map(rmap), **asdict(config), "wall_s": wall_s}
    h5 = save_reachability(out / "reachability.h5", rmap)
    png = plot_reachability(rmap, out / "reachability.png", title=(
        f"{config.object}: share of {len(rmap.theta)} push directions the UR-10 can execute "
        f"\n(every {config.step * 100:.0f} cm, {config.distance * 100:.0f} cm push); "
        f"{metrics['region_pushable_share'] * 100:.0f} % of the pushes in the region"))
    files = {"map": h5, "figure": png, "metrics": write_metrics(out / "metrics.json", metrics)}
    return files, metrics


def planner_coverage(rmap: ReachabilityMap, model: Any, goals: np.ndarray, *, planner: str = "inverse",
                     step: float = 0.15, tolerance: float = 0.03, max_expansions: int = 400) -> dict[str, Any]:
    """The share of the region's ``step`` grid points from which the planner finds a plan to each goal,
    with the map as its feasibility test (pure planning, nothing simulated)."""
    from lfd.plan.push_planner import PlannerConfig, plan_pushes
    from lfd.tasks.ur10.feasibility import make_feasibility
    from lfd.tasks.ur10.push_geometry import region_grid
    from lfd.tasks.ur10.push_to_config import plan_distances

    feas = make_feasibility(rmap)
    starts = region_grid(step)
    dists = plan_distances(model)
    cfg = PlannerConfig(tolerance=tolerance, max_expansions=max_expansions, region_points=region_grid(),
                        distances=dists, distance_bounds=(min(dists), max(dists)))
    out: dict[str, Any] = {"starts": len(starts), "goals": []}
    t0 = time.perf_counter()
    for g in np.asarray(goals, dtype=float).reshape(-1, 2):
        found = [plan_pushes(planner, model, s, g, config=cfg, feasible=feas).success for s in starts]
        out["goals"].append({"goal": g.tolist(), "share": float(np.mean(found))})
    out["share"] = float(np.mean([g["share"] for g in out["goals"]])) if out["goals"] else float("nan")
    out["wall_s"] = time.perf_counter() - t0
    return out


__all__ = [
    "REASONS",
    "ReachabilityConfig",
    "compute_reachability",
    "grid",
    "planned_points",
    "planner_coverage",
    "region_mask",
    "summarize_map",
    "write_reachability",
]
