"""Model inversion over push directions and the backward graph of pushes to a goal (study 4.4; pure numpy).

**Inversion**: for a goal ``g`` (2,) [m, world] and each push direction ``theta`` (and push length ``d``),
the start ``s`` from which one push ends at the goal, ``model.predict(s, theta, d) = g``. A model that is
affine in the start (``predict = A(theta, d) s + b(theta, d)``, the study's linear regressions) is
solved exactly, one 2 x 2 system per direction; any other model by damped Newton steps with a
finite-difference Jacobian. Whether a model is affine is found by probing it (:func:`affine_form`).

**Graph** (built here, searched in :mod:`lfd.plan.push_planner`): node 0 is the goal; the predecessors
of a node are the inversions of the model for it, one per direction x length, kept when the injected
``feasible(start_xy, theta, distance)`` says the push can be executed there. A start closer than
``merge`` [m] to an existing node becomes that node, which keeps the graph finite. Nodes are created
lazily (an A* expands only what it needs) and cached, so a graph built once can be inspected by tests.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, PushEffectModel

#: The study's number of push directions, evenly spread over [0, 2 pi).
N_DIRECTIONS = 32

#: ``feasible(start_xy (N, 2), theta (N,), distance (N,)) -> (N,) bool``: can these pushes be executed?
Feasibility = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def push_directions(n: int = N_DIRECTIONS) -> np.ndarray:
    """``n`` push directions (n,) [rad] evenly spread over [0, 2 pi), starting at 0 (world +x)."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return np.arange(n) * (2.0 * np.pi / n)


def always_feasible(start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """The feasibility test that accepts every push."""
    return np.ones(len(np.atleast_2d(start_xy)), dtype=bool)


def _predict(model: PushEffectModel, start: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
    out = model.predict(start, theta, distance if model.uses_distance else None)
    return np.asarray(out, dtype=float).reshape(-1, 2)


def _pair(theta: npt.ArrayLike, distance: npt.ArrayLike | None) -> tuple[np.ndarray, np.ndarray]:
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    d = np.full(th.shape, DEFAULT_PUSH_DISTANCE) if distance is None else \
        np.broadcast_to(np.asarray(distance, dtype=float), th.shape).copy()
    return th, d


# ---------------------------------------------------------------------------------------------- inversion
@dataclass(frozen=True)
class AffineForm:
    """``predict(s, theta_k, d_k) ~ A[k] @ s + b[k]``: ``A`` (K, 2, 2), ``b`` (K, 2) [m]; ``deviation`` [m]
    is the largest miss of that form at the probe points (0 for a model that is affine in the start)."""

    A: np.ndarray
    b: np.ndarray
    deviation: float


#: Probe points [m, world] for the affine test (spread over the table, not on a line).
_PROBES = np.array([[0.31, -0.23], [-0.42, 0.17], [0.12, 0.47], [-0.27, -0.38]])


def affine_form(model: PushEffectModel, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None,
                *, scale: float = 0.3) -> AffineForm:
    """Fit ``A, b`` per direction from predictions at the origin and ``scale`` [m] along x and y, and
    check them at four other points (see :class:`AffineForm`)."""
    th, d = _pair(theta, distance)
    k = len(th)
    pts = np.array([[0.0, 0.0], [scale, 0.0], [0.0, scale]])
    f = _predict(model, np.repeat(pts, k, axis=0), np.tile(th, 3), np.tile(d, 3)).reshape(3, k, 2)
    b = f[0]
    A = np.stack([(f[1] - b) / scale, (f[2] - b) / scale], axis=2)  # columns: d end / d x, d end / d y
    probe = _predict(model, np.repeat(_PROBES, k, axis=0), np.tile(th, len(_PROBES)),
                     np.tile(d, len(_PROBES))).reshape(len(_PROBES), k, 2)
    expect = np.einsum("kij,pj->pki", A, _PROBES) + b[None]
    return AffineForm(A, b, float(np.max(np.abs(probe - expect))))


@dataclass(frozen=True)
class Inversion:
    """Starts from which one push reaches ``goal``.

    Attributes:
        goal: (2,) [m, world].
        theta, distance: (K,) push directions [rad] and lengths [m].
        start: (K, 2) [m, world]; NaN where ``solved`` is false.
        residual: (K,) [m], ``|predict(start) - goal|`` (NaN where unsolved).
        solved: (K,) bool.
        method: ``"affine"`` (exact 2 x 2 solves) or ``"newton"``.
    """

    goal: np.ndarray
    theta: np.ndarray
    distance: np.ndarray
    start: np.ndarray
    residual: np.ndarray
    solved: np.ndarray
    method: str


def is_affine(form: AffineForm, affine_tol: float = 1e-9) -> bool:
    """True if the probed form fits the model (deviation within ``affine_tol`` [m], relative to 1 m)."""
    return form.deviation <= affine_tol * max(1.0, float(np.max(np.abs(form.b))))


def invert_push(model: PushEffectModel, goal_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None, *, tol: float = 1e-4, max_iter: int = 40,
                affine_tol: float = 1e-9, step: float = 1e-4, form: AffineForm | None = None) -> Inversion:
    """Solve ``model.predict(start, theta_k, d_k) = goal`` for every direction ``k`` (see the module doc).

    ``tol`` [m]: accepted residual of a numeric solve; ``affine_tol`` [m]: the probe deviation under
    which the model counts as affine; ``step`` [m]: finite-difference step of the Jacobian; ``form``:
    the model's :func:`affine_form` for these directions if already probed (it does not depend on the goal).
    """
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    th, d = _pair(theta, distance)
    k = len(th)
    form = form if form is not None else affine_form(model, th, d)
    if is_affine(form, affine_tol):
        det = np.linalg.det(form.A)
        ok = np.abs(det) > 1e-12
        start = np.full((k, 2), np.nan)
        if ok.any():
            start[ok] = np.linalg.solve(form.A[ok], (goal - form.b[ok])[..., None])[..., 0]
        # residual of the solve itself (the form was verified at the probes)
        res = np.full(k, np.nan)
        if ok.any():
            res[ok] = np.linalg.norm(np.einsum("kij,kj->ki", form.A[ok], start[ok]) + form.b[ok] - goal, axis=1)
        solved = ok & (res <= max(tol, 1e-6))
        return Inversion(goal, th, d, np.where(solved[:, None], start, np.nan), np.where(solved, res, np.nan),
                         solved, "affine")
    # damped Newton from the start that the displacement at the goal suggests
    s = goal - (_predict(model, np.tile(goal, (k, 1)), th, d) - goal)
    r = _predict(model, s, th, d) - goal
    err = np.linalg.norm(r, axis=1)
    ex, ey = np.array([step, 0.0]), np.array([0.0, step])
    for _ in range(max_iter):
        active = err > tol
        if not active.any():
            break
        sa, ta, da = s[active], th[active], d[active]
        jx = (_predict(model, sa + ex, ta, da) - _predict(model, sa - ex, ta, da)) / (2 * step)
        jy = (_predict(model, sa + ey, ta, da) - _predict(model, sa - ey, ta, da)) / (2 * step)
        jac = np.stack([jx, jy], axis=2)
        good = np.abs(np.linalg.det(jac)) > 1e-12
        delta = np.zeros_like(sa)
        if good.any():
            delta[good] = np.linalg.solve(jac[good], r[active][good][..., None])[..., 0]
        lam = np.ones(len(sa))
        best_s, best_r, best_e = sa.copy(), r[active].copy(), err[active].copy()
        for _ in range(6):  # backtracking: halve the step where it does not reduce the miss
            cand = sa - lam[:, None] * delta
            rc = _predict(model, cand, ta, da) - goal
            ec = np.linalg.norm(rc, axis=1)
            better = ec < best_e
            best_s[better], best_r[better], best_e[better] = cand[better], rc[better], ec[better]
            if better.all():
                break
            lam = np.where(better, lam, lam / 2)
        s[active], r[active], err[active] = best_s, best_r, best_e
    solved = np.isfinite(err) & (err <= tol)
    return Inversion(goal, th, d, np.where(solved[:, None], s, np.nan), np.where(solved, err, np.nan), solved,
                     "newton")


def longest_push(model: PushEffectModel, points_xy: npt.ArrayLike, theta: npt.ArrayLike,
                 distance: npt.ArrayLike | None = None, *, margin: float = 1.05) -> float:
    """The longest predicted displacement [m] of any push ``(theta_k, d_k)`` from any of ``points_xy``
    (P, 2), times ``margin``: the denominator of the admissible push-count heuristic."""
    th, d = _pair(theta, distance)
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    p = len(pts)
    end = _predict(model, np.repeat(pts, len(th), axis=0), np.tile(th, p), np.tile(d, p))
    return float(np.max(np.linalg.norm(end - np.repeat(pts, len(th), axis=0), axis=1)) * margin)


# ---------------------------------------------------------------------------------------------- graph
@dataclass(frozen=True)
class PushEdge:
    """One push of the graph: from node ``source`` along ``theta`` [rad] with length ``distance`` [m] the
    object ends at node ``target`` (as the model predicts)."""

    source: int
    target: int
    theta: float
    distance: float
    start: tuple[float, float] | None = None

    def start_xy(self, graph: BackwardGraph) -> np.ndarray:
        """Where the inversion put the push's start (2,) [m] (the source node is within ``merge`` of it)."""
        return graph.position(self.source) if self.start is None else np.asarray(self.start)


class BackwardGraph(Protocol):
    """What the backward A* needs: node positions and the pushes that end at a node."""

    def position(self, node: int) -> np.ndarray:
        """Node position (2,) [m, world]."""
        ...

    def predecessors(self, node: int) -> Sequence[PushEdge]:
        """The pushes ending at ``node``."""
        ...


class ExplicitPushGraph:
    """A hand-made push graph (for tests and small examples): positions (M, 2) and edges."""

    def __init__(self, positions: npt.ArrayLike, edges: Sequence[PushEdge]) -> None:
        self._pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        self._pred: dict[int, list[PushEdge]] = {}
        for e in edges:
            self._pred.setdefault(e.target, []).append(e)

    def position(self, node: int) -> np.ndarray:
        return self._pos[node]

    def predecessors(self, node: int) -> Sequence[PushEdge]:
        return self._pred.get(node, [])


class PushGraph:
    """The backward push graph of ``model`` to ``goal_xy`` (see the module doc).

    Args:
        model: the forward push model.
        goal_xy: (2,) [m, world]: node 0.
        thetas: push directions (T,) [rad] (default the study's 32).
        distances: push lengths (D,) [m] tried per direction (default the study's 0.10 only).
        feasible: :data:`Feasibility` of a push (default: all).
        merge: starts closer than this [m] to an existing node are that node.
        max_nodes: stop adding nodes beyond this many (the search then sees a truncated graph).
    """

    def __init__(self, model: PushEffectModel, goal_xy: npt.ArrayLike, *, thetas: npt.ArrayLike | None = None,
                 distances: npt.ArrayLike | None = None, feasible: Feasibility | None = None,
                 merge: float = 0.005, max_nodes: int = 50_000) -> None:
        self.model = model
        self.goal = np.asarray(goal_xy, dtype=float).reshape(2)
        th = push_directions() if thetas is None else np.asarray(thetas, dtype=float).ravel()
        ds = np.array([DEFAULT_PUSH_DISTANCE]) if distances is None else np.asarray(distances, dtype=float).ravel()
        self.thetas = np.repeat(th, len(ds))
        self.distances = np.tile(ds, len(th))
        self.feasible = feasible or always_feasible
        self.merge = float(merge)
        self.max_nodes = int(max_nodes)
        self._pos: list[np.ndarray] = [self.goal]
        self._cells: dict[tuple[int, int], int] = {self._cell(self.goal): 0}
        self._pred: dict[int, list[PushEdge]] = {}
        self._arrays: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        self.inversions = 0
        self._form = affine_form(model, self.thetas, self.distances)
        self.affine = is_affine(self._form)

    def _cell(self, xy: np.ndarray) -> tuple[int, int]:
        return int(np.floor(xy[0] / self.merge)), int(np.floor(xy[1] / self.merge))

    def __len__(self) -> int:
        return len(self._pos)

    @property
    def positions(self) -> np.ndarray:
        """Positions (M, 2) [m, world] of the nodes created so far (node 0 = the goal)."""
        return np.array(self._pos)

    def position(self, node: int) -> np.ndarray:
        return self._pos[node]

    def predecessor_arrays(self, node: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The feasible pushes that end at ``node`` as arrays: source nodes (E,), theta (E,) [rad],
        distance (E,) [m] and the inversion's exact starts (E, 2) [m] (inverting on first use)."""
        if node in self._arrays:
            return self._arrays[node]
        inv = invert_push(self.model, self._pos[node], self.thetas, self.distances, form=self._form)
        self.inversions += 1
        ok = inv.solved.copy()
        if ok.any():
            ok[ok] = np.asarray(self.feasible(inv.start[ok], inv.theta[ok], inv.distance[ok]), dtype=bool)
        idx = np.flatnonzero(ok)
        starts = inv.start[idx]
        cells = np.floor(starts / self.merge).astype(np.int64)
        src = np.empty(len(idx), dtype=np.int64)
        for n, (cx, cy) in enumerate(cells.tolist()):
            s = self._cells.get((cx, cy))
            if s is None:
                if len(self._pos) >= self.max_nodes:
                    s = -1
                else:
                    s = len(self._pos)
                    self._pos.append(starts[n].copy())
                    self._cells[(cx, cy)] = s
            src[n] = s
        keep = (src >= 0) & (src != node)
        out = (src[keep], inv.theta[idx][keep], inv.distance[idx][keep], starts[keep])
        self._arrays[node] = out
        return out

    def predecessors(self, node: int) -> Sequence[PushEdge]:
        """The feasible pushes that end at ``node`` (see :meth:`predecessor_arrays`)."""
        if node not in self._pred:
            src, th, d, st = self.predecessor_arrays(node)
            self._pred[node] = [PushEdge(int(a), node, float(b), float(c), (float(e[0]), float(e[1])))
                                for a, b, c, e in zip(src, th, d, st, strict=True)]
        return self._pred[node]

    def expand(self, depth: int) -> int:
        """Create every node at most ``depth`` pushes before the goal (breadth first); returns the count."""
        frontier = [0]
        seen = {0}
        for _ in range(depth):
            nxt = []
            for n in frontier:
                for e in self.predecessors(n):
                    if e.source not in seen:
                        seen.add(e.source)
                        nxt.append(e.source)
            frontier = nxt
        return len(self._pos)


__all__ = [
    "N_DIRECTIONS",
    "AffineForm",
    "BackwardGraph",
    "ExplicitPushGraph",
    "Feasibility",
    "Inversion",
    "PushEdge",
    "PushGraph",
    "affine_form",
    "always_feasible",
    "invert_push",
    "is_affine",
    "longest_push",
    "push_directions",
]
