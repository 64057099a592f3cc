"""The repeatability floor experiment: one commanded push repeated from (almost) the same start.

For each of ``states`` start states (a random placement, settled, that the vision finds pushable, and a
push direction that can be planned from it; the push length cycles through ``distances``) the push is
repeated ``repeats`` times. Each repeat puts the object back at the state's true pose moved by a small
perturbation (Gaussian, ``pos_sigma_mm`` per axis and ``yaw_sigma_deg``: the size of the vision error),
lets it settle, locates it by vision with its own depth noise and runs the same command (direction and
length) planned at *that* vision position, as a model's user would: one push cycle
(:mod:`lfd.tasks.ur10.cycle`, tracking deferred: only the end pose is recorded). The spread of the
repeats' end positions about their mean (:mod:`lfd.learn.push_floor`) is the floor no model given these
inputs can beat.

Determinism: state ``s`` draws from ``SeedSequence(seed, spawn_key=(s, 0))``, its repeat ``r`` from
``(s, r + 1)``. Rows are appended to ``rows.jsonl`` one state at a time, so a rerun into the same folder
resumes after the last finished state (with the same options, which ``options.json`` records).
Decisions use vision under the ground-truth fence; the true poses are read only for the record.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError, InvalidInputError
from lfd.learn.push_effect import MIN_PUSH_DISTANCE
from lfd.tasks.ur10.cell import PushCell, PushCellConfig
from lfd.tasks.ur10.collection.config import MAX_PUSH_DISTANCE
from lfd.tasks.ur10.collection.trial import choose_direction
from lfd.tasks.ur10.cycle import CycleSettings, plan_cycle_push, run_cycle, toppled_by_vision


@dataclass(frozen=True)
class FloorConfig:
    """Options of one floor experiment (one object on one surface). Lengths [m], angles [deg]."""

    object: str
    surface: str
    out: str
    states: int = 30
    repeats: int = 10
    distances: tuple[float, ...] = (0.10,)
    seed: int = 0
    pos_sigma_mm: float = 1.0
    yaw_sigma_deg: float = 1.5
    depth_noise_m: float = 0.002
    push_speed: float = 0.25
    vision_hz: float = 5.0
    settle_max_s: float = 4.0
    max_attempts: int = 8

    def validate(self) -> FloorConfig:
        self.cell_config().validate()
        if self.states < 1 or self.repeats < 2:
            raise InvalidInputError(f"states {self.states}, repeats {self.repeats}: expected states >= 1 and "
                                    "repeats >= 2 (a spread needs two ends)")
        if not self.distances or not all(MIN_PUSH_DISTANCE <= d <= MAX_PUSH_DISTANCE for d in self.distances):
            raise InvalidInputError(f"distances {list(self.distances)} m: expected one or more push lengths in "
                                    f"{MIN_PUSH_DISTANCE} .. {MAX_PUSH_DISTANCE} m")
        if self.pos_sigma_mm < 0 or self.yaw_sigma_deg < 0:
            raise InvalidInputError(f"perturbation {self.pos_sigma_mm} mm / {self.yaw_sigma_deg} deg: expected >= 0")
        return self

    def cell_config(self) -> PushCellConfig:
        return PushCellConfig(self.object, self.surface, seed=self.seed, depth_noise_m=self.depth_noise_m)

    def settings(self) -> CycleSettings:
        return CycleSettings(push_speed=self.push_speed, vision_hz=self.vision_hz, settle_max_s=self.settle_max_s,
                             defer_tracking=True)

    def options(self) -> dict[str, Any]:
        """The options that decide the rows (a resumed run must match them)."""
        a = asdict(self)
        a.pop("out")
        a.pop("states")
        a["distances"] = [float(d) for d in self.distances]
        return a


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key)))


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])


def _turned(quat: np.ndarray, dyaw: float) -> np.ndarray:
    """``quat`` (w, x, y, z) turned by ``dyaw`` [rad] about the world vertical."""
    c, s = np.cos(dyaw / 2.0), np.sin(dyaw / 2.0)
    w, x, y, z = quat
    return np.array([c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w])


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def _pushable(ctx: PushCell, det: Any) -> bool:
    rolls = ctx.config.object == "ball"
    return bool(det.found and ctx.scene.in_pushable_region(det.position, margin=0.0)
                and not toppled_by_vision(det, ctx.catalogue.height, rolls=rolls))


def start_state(ctx: PushCell, config: FloorConfig, s: int) -> dict[str, Any] | None:
    """Start state ``s``: a settled random placement the vision finds pushable and a plannable direction
    (up to 10 placements of ``max_attempts`` directions each); its true body pose (7,) for the repeats.
    None if none was found."""
    rng = _rng(config.seed, s, 0)
    distance = float(config.distances[s % len(config.distances)])
    settings = config.settings()
    for _ in range(10):
        pos = ctx.scene.random_object_position(rng, config.object)
        ctx.place(pos, _yaw_quat(rng.uniform(-np.pi, np.pi)))
        ctx.settle(0.3)
        with ctx.cell.ground_truth_fence():
            det = ctx.vision.locate_now(ctx.threshold, rng)
            if not _pushable(ctx, det):
                continue
            for _ in range(config.max_attempts):
                theta = choose_direction(rng, "uniform", det.position, True,
                                         lambda xy: bool(ctx.scene.in_pushable_region(xy, margin=0.0)),
                                         travel=distance + 0.05)
                if plan_cycle_push(ctx, det.position[:2], theta, distance, settings).success:
                    body = ctx.true_body()
                    return {"state": s, "theta": float(theta), "distance": distance,
                            "body": [float(v) for v in np.concatenate(body)]}
    return None


def repeat_push(ctx: PushCell, config: FloorConfig, state: dict[str, Any], r: int) -> dict[str, Any]:
    """Repeat ``r`` of ``state``: perturbed start, vision, the state's command at the vision position,
    one push cycle; the row of what happened (positions (3,) [m, world], yaw [rad])."""
    rng = _rng(config.seed, state["state"], r + 1)
    body = np.asarray(state["body"], dtype=float)
    dxy = rng.normal(0.0, config.pos_sigma_mm / 1000.0, size=2)
    dyaw = float(rng.normal(0.0, np.deg2rad(config.yaw_sigma_deg)))
    ctx.place(body[:3] + np.array([dxy[0], dxy[1], 0.0]), _turned(body[3:7], dyaw))
    ctx.settle(0.3)
    theta, distance = float(state["theta"]), float(state["distance"])
    row: dict[str, Any] = {"state": state["state"], "repeat": r, "theta": theta, "distance": distance,
                           "perturbation_mm_deg": [float(dxy[0] * 1000), float(dxy[1] * 1000),
                                                   float(np.degrees(dyaw))]}
    with ctx.cell.ground_truth_fence():
        det = ctx.vision.locate_now(ctx.threshold, rng)
        with ctx.cell.scoring():
            true0, quat0 = ctx.true_centre()
        cycle = None
        if det.found:
            cycle = run_cycle(ctx, det, theta, distance, rng, settings=config.settings())
        with ctx.cell.scoring():
            true1, quat1 = ctx.true_centre()
    oc = cycle.outcome if cycle is not None else None
    row.update({
        "executed": bool(cycle is not None and cycle.executed),
        "reason": cycle.reason if cycle is not None else "object_not_found",
        "success": bool(oc is not None and oc.success), "slipped": bool(oc is not None and oc.slipped),
        "toppled": bool(oc is not None and oc.toppled), "stuck": bool(oc is not None and oc.stuck),
        "still": bool(cycle.still) if cycle is not None else False,
        "start_true": true0.tolist(), "start_vision": det.position.tolist(),
        "end_true": true1.tolist(), "end_vision": (cycle.end if cycle is not None else np.full(3, np.nan)).tolist(),
        "yaw_start_true": _yaw(quat0), "yaw_end_true": _yaw(quat1),
    })
    return row


def _read_rows(path: Path) -> list[dict[str, Any]]:
    rows = []
    if path.is_file():
        for line in path.read_text().splitlines():
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except ValueError:
                break  # a state cut off mid-line by a kill: it is rerun
    return rows


def run_floor(config: FloorConfig, *, progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run (or resume) the experiment into ``config.out``; every row of the folder's states."""
    config.validate()
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    opt_path, rows_path = out / "options.json", out / "rows.jsonl"
    if opt_path.is_file():
        old = json.loads(opt_path.read_text())
        if old != json.loads(json.dumps(config.options())):
            raise DataFileError(f"{out} holds a floor run with other options ({old}); choose another --out")
    opt_path.write_text(json.dumps(config.options(), indent=2) + "\n")
    rows = _read_rows(rows_path)
    by_state: dict[int, list[dict[str, Any]]] = {}
    for row in rows:
        by_state.setdefault(int(row["state"]), []).append(row)
    done = {s for s, rs in by_state.items() if len(rs) == config.repeats or rs[0].get("no_state")}
    rows = [r for s in sorted(done) for r in by_state[s]]
    rows_path.write_text("".join(json.dumps(r) + "\n" for r in rows))  # drop a half-written state
    ctx: PushCell | None = None  # loaded only if a state is missing
    try:
        for s in range(config.states):
            if progress:
                progress(s, config.states)
            if s in done:
                continue
            ctx = ctx or PushCell(config.cell_config())
            state = start_state(ctx, config, s)
            new = [{"state": s, "no_state": True}] if state is None else \
                [repeat_push(ctx, config, state, r) for r in range(config.repeats)]
            with rows_path.open("a") as f:
                f.write("".join(json.dumps(r) + "\n" for r in new))
            rows += new
        if progress:
            progress(config.states, config.states)
    finally:
        if ctx is not None:
            ctx.close()
    return [r for r in rows if int(r["state"]) < config.states]



def usable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows a push model would train and be scored on (as ``stack_pushes``): executed, not toppled or
    stuck by vision, start and end seen."""
    return [r for r in rows if r.get("executed") and not r.get("toppled") and not r.get("stuck")
            and np.all(np.isfinite(r["start_vision"])) and np.all(np.isfinite(r["end_vision"]))]


def floor_report(rows: list[dict[str, Any]], *, n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Per push length and over all: the floor of the true end positions (and of the vision ends), the
    vision error of the start and end [m], and linear extrapolation's RMSE on the same pushes."""
    from lfd.learn.push_floor import floor_summary

    good = usable(rows)
    out: dict[str, Any] = {"rows": len([r for r in rows if not r.get("no_state")]), "usable": len(good),
                           "states_without_a_plannable_push": len([r for r in rows if r.get("no_state")]),
                           "by_distance": {}}
    lengths = sorted({float(r["distance"]) for r in good})
    for key, sel in [*[(f"{d:.2f}", [r for r in good if float(r["distance"]) == d]) for d in lengths],
                     ("all", good)]:
        if not sel:
            continue
        g = np.array([r["state"] for r in sel])
        th = np.array([r["theta"] for r in sel])
        d = np.array([r["distance"] for r in sel])
        s_v = np.array([r["start_vision"] for r in sel])[:, :2]
        s_t = np.array([r["start_true"] for r in sel])[:, :2]
        e_v = np.array([r["end_vision"] for r in sel])[:, :2]
        e_t = np.array([r["end_true"] for r in sel])[:, :2]
        ext = s_v + d[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
        err0, err1 = np.linalg.norm(s_v - s_t, axis=1), np.linalg.norm(e_v - e_t, axis=1)
        true = floor_summary(g, e_t, th, n_boot=n_boot, rng=np.random.default_rng(seed))
        ext_rmse = float(np.sqrt(np.mean(np.sum((ext - e_t) ** 2, axis=1))))
        out["by_distance"][key] = {
            **true, "floor_vision_end_m": floor_summary(g, e_v, th, n_boot=0)["floor_m"],
            "start_spread_true_m": floor_summary(g, s_t, th, n_boot=0)["floor_m"],
            "vision_err_start_median_m": float(np.median(err0)), "vision_err_start_rms_m": float(np.sqrt(np.mean(
                err0 ** 2))), "vision_err_end_median_m": float(np.median(err1)),
            "vision_err_end_rms_m": float(np.sqrt(np.mean(err1 ** 2))),
            "travel_mean_m": float(np.mean(np.linalg.norm(e_t - s_t, axis=1))),
            "extrapolation_rmse_m": ext_rmse, "floor_over_extrapolation": true["floor_m"] / ext_rmse,
            "slipped_share": float(np.mean([r["slipped"] for r in sel])),
        }
    return out


__all__ = ["FloorConfig", "floor_report", "repeat_push", "run_floor", "start_state", "usable"]
