"""lfd/UR10Push-v0: Gymnasium's env checker, the FetchPush reward on batches, seeded resets, pickling by
constructor arguments, and a two-env AsyncVectorEnv step. Short episodes (max_pushes 2-3) keep it fast."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lfd.envs  # noqa: F401  (registers the id)
from lfd.envs import ENV_ID, UR10PushEnv
from lfd.errors import InvalidInputError
from lfd.sim import ur10_scene


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, object="brick", surface="wood", max_pushes=3, render_mode="rgb_array")
    yield e
    e.close()


# ------------------------------------------------------------------ no cell needed (lazy construction)
def _by_hand(a, b):
    """Distance per row by an explicit loop over the batch (the reference)."""
    a2, b2 = np.reshape(a, (-1, 2)), np.reshape(b, (-1, 2))
    return np.array([((x[0] - y[0]) ** 2 + (x[1] - y[1]) ** 2) ** 0.5 for x, y in zip(a2, b2, strict=True)])


@pytest.mark.parametrize("shape", [(7,), (3, 4)])
def test_compute_reward_on_batches_matches_an_independent_formula(shape):
    rng = np.random.default_rng(0)
    a = rng.uniform(-0.6, 0.6, size=(*shape, 2))
    b = a + rng.normal(0, 0.05, size=(*shape, 2))  # around the 5 cm threshold
    d = _by_hand(a, b).reshape(shape)
    sparse = UR10PushEnv(reward_type="sparse").compute_reward(a, b, {})
    dense = UR10PushEnv(reward_type="dense").compute_reward(a, b, {})
    assert sparse.shape == shape and dense.shape == shape
    np.testing.assert_array_equal(sparse, np.where(d > 0.05, -1.0, 0.0))
    assert sparse.dtype == np.float32
    np.testing.assert_allclose(dense, -d, rtol=1e-12)
    assert 0 < int((sparse == 0).sum()) < sparse.size  # both cases occur
    # a single pair gives a scalar, as FetchPush's HER relabelling expects
    assert float(UR10PushEnv().compute_reward([0.1, 0.2], [0.1, 0.26], {})) == -1.0


@pytest.mark.parametrize("action_type,length_range", [("continuous", None), ("continuous", (0.02, 0.12)),
                                                      ("discrete", None), ("discrete", (0.02, 0.12))])
def test_actions_encode_and_decode(action_type, length_range):
    e = UR10PushEnv(action_type=action_type, length_range=length_range)
    if action_type == "discrete" and length_range is None:
        assert e.action_space == gym.spaces.Discrete(32)
    for theta in np.linspace(-np.pi + 0.01, np.pi - 0.01, 9):
        a = e.encode_action(theta, 0.07)
        assert e.action_space.contains(a)
        th, d = e.decode_action(a)
        step = 2 * np.pi / 32 / 2 if action_type == "discrete" else 1e-5
        assert abs((th - theta + np.pi) % (2 * np.pi) - np.pi) <= step + 1e-6
        assert d == pytest.approx(0.07 if length_range else 0.10, abs=1e-6)
    if action_type == "continuous":
        bad = np.full(e.action_space.shape, 2.0, dtype=np.float32)
    else:
        bad = 99 if length_range is None else {"direction": 99, "length": np.zeros(1, dtype=np.float32)}
    with pytest.raises(InvalidInputError):
        e.decode_action(bad)


def test_bad_options_name_the_choices():
    with pytest.raises(InvalidInputError, match="Available objects"):
        UR10PushEnv(object="cube")
    with pytest.raises(InvalidInputError, match="Available"):
        UR10PushEnv(reward_type="shaped")
    with pytest.raises(InvalidInputError, match="length_range"):
        UR10PushEnv(length_range=(0.1, 0.5))
    with pytest.raises(InvalidInputError, match="max_pushes"):
        UR10PushEnv(max_pushes=0)


# ------------------------------------------------------------------ with the cell
def test_env_checker_passes(env):
    check_env(env.unwrapped)  # made by gym.make: its spec lets the checker make it again (render, close)


@pytest.mark.slow
@pytest.mark.parametrize("kwargs", [{"action_type": "discrete"},
                                    {"action_type": "discrete", "length_range": (0.02, 0.12)},
                                    {"length_range": (0.02, 0.12), "reward_type": "dense"}])
def test_env_checker_passes_for_the_other_action_spaces(kwargs):
    e = gym.make(ENV_ID, max_pushes=2, **kwargs)
    try:
        check_env(e.unwrapped, skip_render_check=True)
    finally:
        e.close()


def test_seeded_reset_is_deterministic_and_in_the_region(env):
    obs1, info1 = env.reset(seed=11)
    obs2, info2 = env.reset(seed=11)
    for k in obs1:
        np.testing.assert_array_equal(obs1[k], obs2[k])
    assert info1["start_xy"] == info2["start_xy"]
    obs3, _ = env.reset(seed=12)
    assert not np.allclose(obs1["desired_goal"], obs3["desired_goal"])
    for o in (obs1, obs3):
        goal = o["desired_goal"]
        assert ur10_scene.in_pushable_region(goal)
        assert ur10_scene.in_pushable_region(o["achieved_goal"])
        assert np.linalg.norm(goal - o["achieved_goal"]) >= 0.15 - 0.01  # vision is within 1 cm of the start
    # vision agrees with the ground truth the env reports for scoring
    assert abs(info1["distance_m"] - info1["error_true_m"]) < 0.01
    assert info1["is_success"] == 0.0


def test_unexecutable_push_leaves_the_object_and_names_the_reason(env):
    # pushing away from the table centre at the far rim needs a pre-push pose the 45 deg tool cannot reach
    base = env.unwrapped
    obs, _ = env.reset(seed=3, options={"start": (0.0, -0.48), "goal": (0.0, -0.2), "yaw": 0.0})
    obs2, reward, term, trunc, info = env.step(base.encode_action(np.pi / 2))
    assert not info["executed"] and info["skip_reason"] in ("approach_ik", "push_line", "descent_line",
                                                            "approach_dome", "retreat_line")
    np.testing.assert_array_equal(obs2["achieved_goal"], obs["achieved_goal"])
    assert reward == -1.0 and not term and not trunc


def test_pickles_by_constructor_arguments(env):
    base = env.unwrapped
    copy = pickle.loads(pickle.dumps(base))
    assert isinstance(copy, UR10PushEnv) and copy is not base
    assert copy.kwargs == base.kwargs
    try:
        o1, _ = base.reset(seed=21)
        o2, _ = copy.reset(seed=21)
        for k in o1:
            np.testing.assert_array_equal(o1[k], o2[k])
    finally:
        copy.close()


def test_async_vector_env_of_two_steps_once(env):
    # the envs travel to the spawned workers pickled, i.e. by their constructor arguments
    envs = [UR10PushEnv(max_pushes=2) for _ in range(2)]
    venv = gym.vector.AsyncVectorEnv([(lambda e=e: e) for e in envs], context="spawn")
    try:
        obs, _ = venv.reset(seed=[31, 32])
        assert obs["observation"].shape == (2, 10) and obs["desired_goal"].shape == (2, 2)
        # each sub-env is the single env with that seed
        single, _ = env.reset(seed=31)
        np.testing.assert_array_equal(obs["desired_goal"][0], single["desired_goal"])
        assert not np.allclose(obs["desired_goal"][0], obs["desired_goal"][1])
        obs, reward, term, trunc, info = venv.step(np.zeros((2, 1), dtype=np.float32))
        assert reward.shape == (2,) and term.shape == (2,) and info["is_success"].shape == (2,)
        np.testing.assert_array_equal(
            reward, env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
    finally:
        venv.close()


# ------------------------------------------------------------------ the policies
def _mean_travel_model():
    from lfd.learn.push_baselines import MeanTravelBaseline

    return MeanTravelBaseline(0.13, per_metre=1.0)  # straight along the push, 1.3 x its length


def test_planner_policy_pushes_toward_the_goal_and_avoids_an_unexecutable_push():
    from lfd.envs.policies import PlannerPolicy

    e = UR10PushEnv(length_range=(0.02, 0.12))
    pol = PlannerPolicy(e, _mean_travel_model(), planner="forward")
    obs = {"achieved_goal": np.array([-0.3, -0.4]), "desired_goal": np.array([0.0, -0.4]),
           "observation": np.zeros(10)}
    th, d = e.decode_action(pol(obs, {}))
    assert abs(np.arctan2(np.sin(th), np.cos(th))) < np.deg2rad(13)  # along +x, the goal's direction
    # the env says the pre-push pose of that push cannot be reached: the next push takes another direction
    th2, _ = e.decode_action(pol(obs, {"executed": False, "skip_reason": "approach_ik"}))
    assert abs(np.arctan2(np.sin(th2 - th), np.cos(th2 - th))) > 1e-3
    # a discrete env gets one of its 32 directions
    e32 = UR10PushEnv(action_type="discrete")
    pol32 = PlannerPolicy(e32, _mean_travel_model())
    a = pol32(obs, {})
    assert e32.action_space.contains(a) and np.cos(e32.decode_action(a)[0]) > 0.5
    assert pol32.last_plan.success and np.linalg.norm(pol32.last_plan.path[-1] - obs["desired_goal"]) <= 0.03 + 1e-9


def test_planner_policy_after_failure_direction_never_retries_a_failed_direction():
    from lfd.envs.policies import PlannerPolicy

    e = UR10PushEnv(length_range=(0.02, 0.12))
    pol = PlannerPolicy(e, _mean_travel_model(), after_failure="direction")
    obs = {"achieved_goal": np.array([-0.3, -0.4]), "desired_goal": np.array([0.0, -0.4]),
           "observation": np.zeros(10)}
    pol(obs, {})
    thetas = []
    for reason in ("push_line", "approach_ik", "push_line", "push_line"):
        thetas.append(e.decode_action(pol(obs, {"executed": False, "skip_reason": reason}))[0] % (2 * np.pi))
    k = np.asarray(thetas) / (2 * np.pi / 32)
    np.testing.assert_allclose(k, np.round(k), atol=1e-4)  # exactly planned directions (no re-aiming)
    assert len(set(np.round(k).astype(int) % 32)) == len(k)  # each failed direction excluded for good


@pytest.mark.slow
def test_planner_policy_reaches_a_goal_in_the_cell():
    from lfd.envs.policies import PlannerPolicy

    e = UR10PushEnv("brick", "wood", length_range=(0.02, 0.12), max_pushes=4, terminate_on_success=True)
    try:
        pol = PlannerPolicy(e, _mean_travel_model(), planner="forward")
        obs, info = e.reset(seed=2, options={"start": (-0.2, -0.4), "goal": (0.05, -0.4), "yaw": 0.0})
        term = trunc = False
        while not (term or trunc):
            obs, reward, term, trunc, info = e.step(pol(obs, info))
        assert info["is_success"] == 1.0 and reward == 0.0 and term and not trunc
        assert info["error_true_m"] < 0.05 + 0.01  # vision and truth agree within 1 cm
    finally:
        e.close()


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # with the other Ray tests, in one test process (tests/test_parallel_backend.py)
def test_env_travels_to_a_ray_worker(env):
    ray = pytest.importorskip("ray")

    @ray.remote
    def first_observation(e, seed):
        try:
            return e.reset(seed=seed)[0]
        finally:
            e.close()

    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.get(first_observation.remote(UR10PushEnv("brick", "wood", max_pushes=3), 41))
    finally:
        ray.shutdown()
    local, _ = env.reset(seed=41)
    for k in local:
        np.testing.assert_array_equal(remote[k], local[k])
