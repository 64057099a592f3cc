"""The UR-10 push cell as a goal-conditioned Gymnasium environment (``lfd/UR10Push-v0``).

One step is one push of the study's primitive (:mod:`lfd.tasks.ur10.push_primitive`), run as one push cycle
(:func:`lfd.tasks.ur10.cycle.run_cycle`: plan from home, push while tracking, wait until vision says the
object is still), then the arm returns home and the four depth cameras locate the object again. The
conventions are Gymnasium-Robotics' FetchPush ones:

- observation: a dict with ``observation`` (10,) = object position by vision (3,) [m, world], tool
  position (3,) [m, world], object minus tool (3,) [m], and 1.0 / 0.0 whether the cameras saw the object
  (when they did not, the last seen position is kept); ``achieved_goal`` (2,) = the object's xy by vision
  [m, world]; ``desired_goal`` (2,) = the goal xy [m, world]. All float64.
- :meth:`UR10PushEnv.compute_reward` ``(achieved_goal, desired_goal, info)``, vectorised over leading
  batch axes: ``sparse`` ``-(d > distance_threshold)`` (float32, as Fetch), ``dense`` ``-d``, d the xy
  distance [m].
- ``info["is_success"]``: 1.0 when the object is within ``distance_threshold`` (5 cm) of the goal by
  vision, else 0.0 (a float, as Fetch). ``info["error_true_m"]``: the same distance measured on the
  ground truth, read only inside ``cell.scoring()`` (for evaluation; never used by the env's decisions).

Actions (``action_type``): ``"continuous"``: a Box in [-1, 1] whose first entry times pi is the push
direction theta [rad] about world z; ``"discrete"``: ``Discrete(n_directions)`` (the study's 32), direction
k is ``k * 2 pi / n`` (the planners' :func:`lfd.plan.push_graph.push_directions`). With ``length_range``
(lo, hi) [m] the push length is part of the action: a second Box entry in [-1, 1] mapped linearly onto
[lo, hi] (for ``discrete`` the action is then a Dict ``{"direction", "length"}``); without it every push
is ``push_distance`` (the study's 10 cm). :meth:`UR10PushEnv.encode_action` turns (theta, length) into an
action. A push the primitive cannot plan (``approach_ik``, ``push_line``, ...) moves nothing: the object
stays where it is and ``info["skip_reason"]`` names why; an approach that collided is also reported
there, and the object is observed where it then lies.

Episodes: ``reset(seed=...)`` draws the start (10 cm inside the pushable region), the yaw and the goal
(5 cm inside it, at least ``min_goal_distance`` from the start) from the env's ``np_random``; every
vision noise draw also comes from it, so a seeded episode is reproducible. ``reset(options={"start":
(x, y), "goal": (x, y), "yaw": a})`` fixes any of them. An episode is *truncated* after ``max_pushes``
steps (push attempts, executed or not) and *terminated* (failure) when the object left the table (the
cameras no longer find it on the table, with the arm at home); with ``terminate_on_success`` also when
the goal is reached (Fetch never terminates; this saves simulation when evaluating).

Obstacles (``obstacles=N``, ``obstacle_seed``): N fixed boxes on the table, the layout of ``collect pushes
--obstacles N --seed obstacle_seed`` and of ``push-to`` with that seed
(:func:`lfd.tasks.ur10.push_obstacles.layout_for`), fixed for the env's life. When the cell is built the
cameras survey the table with the object parked (:func:`lfd.tasks.ur10.push_obstacles.survey_obstacles`); the
observation then holds ``obstacles`` (N, 6): per sensed footprint its centre (2,) [m, world], half sides (2,)
[m], yaw [rad] and 1.0 (rows of boxes not sensed: zeros), never the true boxes. Starts keep the gripper's room
and goals the object's radius plus 2 cm from every sensed footprint. ``info`` adds, by ground truth for
scoring, the control steps of the push with the object (``obstacle_contact_steps_true``) and the arm
(``arm_obstacle_contact_steps_true``) touching a box.

``render_mode="rgb_array"``: an overhead view of the cell (H, W, 3) uint8 with the goal as a green disc.

The env pickles by its constructor arguments (:meth:`__reduce__`): the copy is a fresh env, its episode
state is not carried over (reset it), which is what :class:`gymnasium.vector.AsyncVectorEnv` and Ray
workers need.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from lfd.errors import InvalidInputError
from lfd.validation import check_choice

#: Gymnasium id of the environment (registered by ``import lfd.envs``).
ENV_ID = "lfd/UR10Push-v0"
ACTION_TYPES = ("continuous", "discrete")
REWARD_TYPES = ("sparse", "dense")
OBS_SIZE = 10
#: Longest push length the env accepts [m] (the collection's limit: the tool stays on the table).
MAX_PUSH_LENGTH = 0.20
#: The lengths of the push-planning datasets (``--distance-range 0.02 0.12``) [m]: where models know the push.
DEFAULT_LENGTH_RANGE = (0.02, 0.12)


def goal_distance(achieved_goal: npt.ArrayLike, desired_goal: npt.ArrayLike) -> np.ndarray:
    """Euclidean distance [m] over the last axis of (..., 2) goal arrays: shape (...)."""
    a = np.asarray(achieved_goal, dtype=float)
    b = np.asarray(desired_goal, dtype=float)
    return np.asarray(np.linalg.norm(a - b, axis=-1))


def _rebuild(kwargs: dict[str, Any]) -> UR10PushEnv:
    return UR10PushEnv(**kwargs)


class UR10PushEnv(gym.Env[dict[str, np.ndarray], Any]):
    """The UR-10 push cell with the push primitive as the action (see the module doc).

    Args:
        object: ``ball``, ``duck`` or ``brick``; surface: ``wood`` or ``rubber``.
        action_type: ``continuous`` (Box angle) or ``discrete`` (``Discrete(n_directions)``).
        n_directions: directions of the discrete action (the study: 32).
        length_range: (lo, hi) [m] to make the push length part of the action, else None.
        push_distance: the fixed push length without ``length_range`` [m].
        reward_type: ``sparse`` or ``dense``; distance_threshold: success radius [m].
        max_pushes: steps per episode before truncation.
        min_goal_distance: the goal's least distance from the start [m].
        terminate_on_success: end the episode when the goal is reached (by vision).
        render_mode: None or ``rgb_array``; render_width, render_height: its size [px].
        depth_noise_m: the depth cameras' noise std [m]; settle_max_s: longest wait for the object to
            come to rest after a push [s]; push_speed: peak tool speed of the push line [m/s].
        obstacles: fixed boxes on the table (0 to 6; see the module doc); obstacle_seed: their layout's seed.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, object: str = "brick", surface: str = "wood", *, action_type: str = "continuous",
                 n_directions: int = 32, length_range: tuple[float, float] | None = None,
                 push_distance: float = 0.10, reward_type: str = "sparse", distance_threshold: float = 0.05,
                 max_pushes: int = 10, min_goal_distance: float = 0.15, terminate_on_success: bool = False,
                 render_mode: str | None = None, render_width: int = 320, render_height: int = 240,
                 depth_noise_m: float = 0.002, settle_max_s: float = 4.0, push_speed: float = 0.25,
                 obstacles: int = 0, obstacle_seed: int = 0) -> None:
        from lfd.tasks.ur10.cell import OBJECT_NAMES, SURFACE_NAMES

        self._kwargs: dict[str, Any] = dict(
            object=object, surface=surface, action_type=action_type, n_directions=n_directions,
            length_range=None if length_range is None else (float(length_range[0]), float(length_range[1])),
            push_distance=push_distance, reward_type=reward_type, distance_threshold=distance_threshold,
            max_pushes=max_pushes, min_goal_distance=min_goal_distance, terminate_on_success=terminate_on_success,
            render_mode=render_mode, render_width=render_width, render_height=render_height,
            depth_noise_m=depth_noise_m, settle_max_s=settle_max_s, push_speed=push_speed, obstacles=obstacles,
            obstacle_seed=obstacle_seed)
        check_choice(object, OBJECT_NAMES, "object")
        check_choice(surface, SURFACE_NAMES, "surface")
        check_choice(action_type, ACTION_TYPES, "action_type")
        check_choice(reward_type, REWARD_TYPES, "reward_type")
        if render_mode is not None:
            check_choice(render_mode, self.metadata["render_modes"], "render_mode")
        if int(n_directions) < 2:
            raise InvalidInputError(f"n_directions must be >= 2, got {n_directions}")
        if int(max_pushes) < 1:
            raise InvalidInputError(f"max_pushes must be >= 1, got {max_pushes}")
        if not 0.0 < float(distance_threshold) <= 0.5:
            raise InvalidInputError(f"distance_threshold must be in (0, 0.5] m, got {distance_threshold}")
        if not 0.0 < float(push_distance) <= MAX_PUSH_LENGTH:
            raise InvalidInputError(f"push_distance must be in (0, {MAX_PUSH_LENGTH}] m, got {push_distance}")
        if length_range is not None:
            lo, hi = (float(v) for v in length_range)
            if not 0.0 < lo < hi <= MAX_PUSH_LENGTH:
                raise InvalidInputError(f"length_range {lo} .. {hi} m: expected 0 < lo < hi <= {MAX_PUSH_LENGTH} m")
        if not 0.0 <= float(min_goal_distance) <= 0.8:
            raise InvalidInputError(f"min_goal_distance must be in [0, 0.8] m, got {min_goal_distance}")
        if not (16 <= int(render_width) <= 1280 and 16 <= int(render_height) <= 960):
            raise InvalidInputError(f"render_width/height: expected 16..1280 / 16..960 px, got {render_width} / "
                                    f"{render_height}")
        if float(depth_noise_m) < 0 or float(settle_max_s) <= 0 or float(push_speed) <= 0:
            raise InvalidInputError(f"depth_noise_m {depth_noise_m}, settle_max_s {settle_max_s}, push_speed "
                                    f"{push_speed}: expected depth_noise_m >= 0 [m], settle_max_s > 0 [s] and "
                                    "push_speed > 0 [m/s]")

        from lfd.sim.obstacles import MAX_OBSTACLES

        if not (isinstance(obstacles, int | np.integer) and 0 <= obstacles <= MAX_OBSTACLES) or \
                not isinstance(obstacle_seed, int | np.integer):
            raise InvalidInputError(f"obstacles {obstacles!r}, obstacle_seed {obstacle_seed!r}: expected integers, "
                                    f"obstacles 0 to {MAX_OBSTACLES}")
        self.n_obstacles = int(obstacles)
        self.layout = None  # the true boxes (an lfd.sim.obstacles.ObstacleLayout): the scene, never observed
        if self.n_obstacles:
            from lfd.tasks.ur10.push_obstacles import layout_for

            self.layout = layout_for(int(obstacle_seed), self.n_obstacles, object)
        self._obstacles: Any = None  # the table survey (lfd.tasks.ur10.collection.obstacles.TrialObstacles)
        self.object_name, self.surface = object, surface
        self.action_type, self.n_directions = action_type, int(n_directions)
        self.length_range = self._kwargs["length_range"]
        self.push_distance = float(push_distance)
        self.reward_type, self.distance_threshold = reward_type, float(distance_threshold)
        self.max_pushes, self.min_goal_distance = int(max_pushes), float(min_goal_distance)
        self.terminate_on_success = bool(terminate_on_success)
        self.render_mode = render_mode
        self._render_size = (int(render_width), int(render_height))
        self.action_space = self._make_action_space()
        pos_box = spaces.Box(-3.0, 3.0, shape=(OBS_SIZE,), dtype=np.float64)
        obs_spaces: dict[str, spaces.Space[Any]] = {
            "observation": pos_box, "achieved_goal": spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64),
            "desired_goal": spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)}
        if self.n_obstacles:
            obs_spaces["obstacles"] = spaces.Box(-3.0, 3.0, shape=(self.n_obstacles, 6), dtype=np.float64)
        self.observation_space = spaces.Dict(obs_spaces)  # type: ignore[assignment]
        self._ctx: Any = None  # the cell is built lazily (constructing an env stays cheap)
        self._renderer: Any = None  # an lfd.viz.push_scene.OverheadView, built on the first render
        self._det: Any = None
        self._last_pos = np.zeros(3)
        self._goal = np.zeros(2)
        self._pushes = 0

    # ---------------------------------------------------------------- pickling (by constructor arguments)
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        return _rebuild, (dict(self._kwargs),)

    @property
    def kwargs(self) -> dict[str, Any]:
        """The constructor arguments (a copy): what the env pickles by."""
        return dict(self._kwargs)

    # ---------------------------------------------------------------- spaces and actions
    def _make_action_space(self) -> spaces.Space[Any]:
        if self.action_type == "discrete":
            if self.length_range is None:
                return spaces.Discrete(self.n_directions)
            return spaces.Dict({"direction": spaces.Discrete(self.n_directions),
                                "length": spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)})
        return spaces.Box(-1.0, 1.0, shape=(1 if self.length_range is None else 2,), dtype=np.float32)

    def _length_from_unit(self, u: float) -> float:
        assert self.length_range is not None
        lo, hi = self.length_range
        return float(lo + (np.clip(u, -1.0, 1.0) + 1.0) / 2.0 * (hi - lo))

    def decode_action(self, action: Any) -> tuple[float, float]:
        """(theta [rad] in [-pi, pi) or [0, 2 pi), length [m]) of an action of :attr:`action_space`."""
        if not self.action_space.contains(self._as_space_type(action)):
            raise InvalidInputError(f"action {action!r} is not in the action space {self.action_space}")
        a = self._as_space_type(action)
        if self.action_type == "discrete":
            k = int(a["direction"] if isinstance(a, dict) else a)
            theta = k * 2.0 * np.pi / self.n_directions
            length = self._length_from_unit(float(a["length"][0])) if isinstance(a, dict) else self.push_distance
            return float(theta), float(length)
        theta = float(np.clip(a[0], -1.0, 1.0)) * np.pi
        length = self._length_from_unit(float(a[1])) if self.length_range is not None else self.push_distance
        return theta, length

    def _as_space_type(self, action: Any) -> Any:
        if isinstance(self.action_space, spaces.Box):
            return np.asarray(action, dtype=np.float32).reshape(self.action_space.shape)
        if isinstance(self.action_space, spaces.Discrete):
            return np.int64(np.asarray(action).reshape(()))
        return {"direction": np.int64(np.asarray(action["direction"]).reshape(())),
                "length": np.asarray(action["length"], dtype=np.float32).reshape(1)}

    def encode_action(self, theta: float, length: float | None = None) -> Any:
        """The action nearest to a push along ``theta`` [rad] of ``length`` [m] (clipped to the length
        range; ignored without one). Discrete: the nearest of the ``n_directions``."""
        th = float(theta)
        unit_len = None
        if self.length_range is not None:
            lo, hi = self.length_range
            d = float(np.clip(self.push_distance if length is None else length, lo, hi))
            unit_len = np.float32(2.0 * (d - lo) / (hi - lo) - 1.0)
        if self.action_type == "discrete":
            k = int(np.round((th % (2.0 * np.pi)) / (2.0 * np.pi / self.n_directions))) % self.n_directions
            if unit_len is None:
                return np.int64(k)
            return {"direction": np.int64(k), "length": np.array([unit_len], dtype=np.float32)}
        a = ((th + np.pi) % (2.0 * np.pi)) - np.pi
        vals = [a / np.pi] if unit_len is None else [a / np.pi, unit_len]
        return np.clip(np.asarray(vals, dtype=np.float32), -1.0, 1.0)

    # ---------------------------------------------------------------- reward (FetchPush's form, batched)
    def compute_reward(self, achieved_goal: npt.ArrayLike, desired_goal: npt.ArrayLike,
                       info: Any = None) -> np.ndarray:
        """Reward of (..., 2) achieved/desired goals [m]: ``sparse`` -(d > threshold) as float32,
        ``dense`` -d [m] (``info`` is accepted for the GoalEnv signature and not used)."""
        d = goal_distance(achieved_goal, desired_goal)
        if self.reward_type == "sparse":
            return -(d > self.distance_threshold).astype(np.float32)
        return -d

    def compute_terminated(self, achieved_goal: npt.ArrayLike, desired_goal: npt.ArrayLike, info: Any = None) -> bool:
        """Gymnasium-Robotics' hook: terminated for goal reasons (only with ``terminate_on_success``)."""
        return bool(self.terminate_on_success and np.all(goal_distance(achieved_goal, desired_goal)
                                                         <= self.distance_threshold))

    # ---------------------------------------------------------------- cell
    def _context(self) -> Any:
        if self._ctx is None:
            from lfd.tasks.ur10.cell import PushCell, PushCellConfig

            boxes = self.layout.boxes if self.layout is not None else ()
            self._ctx = PushCell(PushCellConfig(self.object_name, self.surface, obstacles=boxes,
                                                depth_noise_m=float(self._kwargs["depth_noise_m"])).validate())
            if self.n_obstacles:
                from lfd.tasks.ur10.collection.obstacles import TrialObstacles

                self._obstacles = TrialObstacles.survey(self._ctx, int(self._kwargs["obstacle_seed"]))
        return self._ctx

    def _settings(self) -> Any:
        from lfd.tasks.ur10.cycle import CycleSettings

        return CycleSettings(push_speed=float(self._kwargs["push_speed"]),
                             settle_max_s=float(self._kwargs["settle_max_s"]))

    def _sample_episode(self, options: dict[str, Any]) -> tuple[np.ndarray, float, np.ndarray]:
        from lfd.sim import ur10_scene

        rng = self.np_random
        start = options.get("start")
        goal = options.get("goal")
        start_ok = goal_ok = None
        if self._obstacles is not None:  # clear of the sensed obstacles: the gripper's room, the object's band
            from lfd.tasks.ur10.push_obstacles import clear_of

            start_ok = self._obstacles.placement_ok()
            goal_ok = clear_of(self._obstacles.footprints, self._obstacles.settings.object_band)
        xy = np.asarray(start, dtype=float).reshape(2) if start is not None else \
            ur10_scene.random_object_position(rng, self.object_name, margin=0.10, accept=start_ok)[:2]
        yaw = float(options["yaw"]) if options.get("yaw") is not None else float(rng.uniform(-np.pi, np.pi))
        if goal is not None:
            g = np.asarray(goal, dtype=float).reshape(2)
        else:
            for _ in range(1000):
                g = ur10_scene.random_object_position(rng, self.object_name, margin=0.05, accept=goal_ok)[:2]
                if np.linalg.norm(g - xy) >= self.min_goal_distance:
                    break
            else:
                raise InvalidInputError(f"no goal at least {self.min_goal_distance} m from the start {xy.tolist()}")
        for name, p in (("start", xy), ("goal", g)):
            if not np.all(np.isfinite(p)) or not ur10_scene.in_pushable_region(p):
                raise InvalidInputError(f"{name} {p.tolist()} is outside the pushable region")
        return xy, yaw, g

    def _observe(self) -> Any:
        ctx = self._context()
        return ctx.vision.locate_now(ctx.threshold, self.np_random)

    def _obs(self) -> dict[str, np.ndarray]:
        ctx = self._ctx
        seen = bool(self._det is not None and self._det.found)
        if seen:
            self._last_pos = np.asarray(self._det.position, dtype=float).copy()
        obj = np.clip(self._last_pos, -3.0, 3.0)
        tool = np.clip(np.asarray(ctx.arm.tool_pose()[0], dtype=float), -3.0, 3.0)
        vec = np.concatenate([obj, tool, np.clip(obj - tool, -3.0, 3.0), [1.0 if seen else 0.0]])
        out = {"observation": vec.astype(np.float64),
               "achieved_goal": np.clip(obj[:2], -1.0, 1.0).astype(np.float64),
               "desired_goal": self._goal.astype(np.float64).copy()}
        if self.n_obstacles:
            out["obstacles"] = self.obstacle_observation()
        return out

    def obstacle_observation(self) -> np.ndarray:
        """The sensed obstacles (N, 6): centre x, y [m, world], half sides [m], yaw [rad], 1.0 per footprint the
        survey found (in its order, at most N); zero rows for the rest."""
        rows = np.zeros((self.n_obstacles, 6))
        if self._obstacles is not None:
            for k, f in enumerate(self._obstacles.footprints[:self.n_obstacles]):
                rows[k] = [*f.centre, *f.half, f.yaw, 1.0]
        return np.clip(rows, -3.0, 3.0)

    def _true_error(self) -> tuple[float, bool]:
        """Ground-truth distance to the goal [m] and whether the object is on the table: scoring only."""
        from lfd.sim import ur10_scene

        ctx = self._ctx
        with ctx.cell.scoring():
            true = ctx.true_centre()[0]
            on_table = ur10_scene.object_on_table(ctx.cell, self.object_name)
        return float(np.linalg.norm(true[:2] - self._goal)), bool(on_table)

    def _info(self, obs: dict[str, np.ndarray], **extra: Any) -> dict[str, Any]:
        d = float(goal_distance(obs["achieved_goal"], obs["desired_goal"]))
        err_true, on_table_true = self._true_error()
        info = {"is_success": float(d <= self.distance_threshold), "distance_m": d,
                "error_true_m": err_true, "on_table_true": on_table_true,
                "seen": bool(obs["observation"][9] > 0.5), "pushes": int(self._pushes)}
        info.update(extra)
        return info

    # ---------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Place the object (arm at home) at a start drawn from ``np_random`` (or ``options``), pick
        the goal, locate the object by vision. Returns (observation, info)."""
        super().reset(seed=seed)
        opts = dict(options or {})
        ctx = self._context()
        cell = ctx.cell
        for _ in range(10):
            xy, yaw, goal = self._sample_episode(opts)
            obj = ctx.catalogue
            ctx.place(np.array([xy[0], xy[1], obj.rest_z]), np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]))
            ctx.settle(0.3)
            with cell.ground_truth_fence():
                self._det = self._observe()
            if self._det.found:
                break
            opts.pop("start", None)  # not seen at a fixed start: draw another one
        self._goal = goal.astype(float)
        self._pushes = 0
        obs = self._obs()
        return obs, self._info(obs, start_xy=xy.tolist(), yaw=float(yaw))

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One push (see the module doc). Returns (observation, reward, terminated, truncated, info)."""
        from lfd.control.motion import move_to_joints
        from lfd.sim import ur10_scene
        from lfd.tasks.ur10.cycle import run_cycle

        if self._det is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        theta, length = self.decode_action(action)
        ctx = self._ctx
        start_det = self._det
        counter = None
        if self.n_obstacles:  # contacts with the boxes, by ground truth (scoring only)
            from lfd.tasks.ur10.collection.obstacles import contact_counter

            counter = contact_counter(ctx, None)
        with ctx.cell.ground_truth_fence():
            if start_det.found:
                cyc = run_cycle(ctx, start_det, theta, length, self.np_random, settings=self._settings(),
                                observer=counter)
                moved = cyc.push is not None  # the arm moved (an executed push or a collided approach)
                executed, reason = bool(cyc.executed), str(cyc.reason)
            else:  # the object is not seen: nothing to push at
                cyc, moved, executed, reason = None, False, False, "object_not_found"
            if moved:
                move_to_joints(ctx.arm, ctx.home, check_collisions=False)  # the next plan starts from home
                self._det = self._observe()
        self._pushes += 1
        obs = self._obs()
        pos = self._last_pos
        off_table = not bool(self._det.found) or bool(np.any(np.abs(pos[:2]) > ur10_scene.WALL_INNER))
        oc = cyc.outcome if cyc is not None else None
        info = self._info(obs, executed=executed, skip_reason="" if executed else reason,
                          push_reason=reason if executed else "", theta=float(theta), length_m=float(length),
                          off_table=off_table, toppled=bool(oc is not None and oc.toppled),
                          slipped=bool(oc is not None and oc.slipped), stuck=bool(oc is not None and oc.stuck))
        if counter is not None:
            info.update(obstacle_contact_steps_true=int(counter.object_steps),
                        arm_obstacle_contact_steps_true=int(counter.arm_steps))
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        terminated = bool(off_table or self.compute_terminated(obs["achieved_goal"], obs["desired_goal"], info))
        truncated = bool(not terminated and self._pushes >= self.max_pushes)
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """Overhead RGB view (H, W, 3) uint8 with the goal as a green disc (``rgb_array``), else None."""
        if self.render_mode != "rgb_array":
            return None
        ctx = self._context()
        w, h = self._render_size
        if self._renderer is None:
            from lfd.viz.push_scene import OverheadView

            self._renderer = OverheadView(ctx.cell, w, h)
        return self._renderer.render(self._goal, self.distance_threshold)

    def close(self) -> None:
        """Free the cell and the renderers (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._ctx is not None:
            self._ctx.close()
            self._ctx = None
        self._det = None


__all__ = [
    "ACTION_TYPES",
    "DEFAULT_LENGTH_RANGE",
    "ENV_ID",
    "MAX_PUSH_LENGTH",
    "REWARD_TYPES",
    "UR10PushEnv",
    "goal_distance",
]
