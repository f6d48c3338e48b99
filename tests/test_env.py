import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import shadowrl
from shadowrl.tasks.reach_avoid.env import ReachAvoidEnv, segments_intersect


def make(**kw):
    return gym.make(shadowrl.ENV_ID, **kw)


def test_registered_with_time_limit():
    env = make()
    assert env.spec.max_episode_steps == 100
    assert isinstance(env, gym.wrappers.TimeLimit)


@pytest.mark.parametrize("kwargs", [{}, {"reward": "dense", "epsilon": 0.02}, {"obstacle_prob": 0.0}])
def test_check_env_without_warnings(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(make(**kwargs).unwrapped)  # unwrapped, but with its spec (render-mode checks need it)
        sb3_check_env(make(**kwargs).unwrapped, warn=True)


def test_observation_layout(blocked_scenario, open_scenario):
    env = ReachAvoidEnv()
    obs, info = env.reset(options=blocked_scenario)
    assert obs.dtype == np.float32
    np.testing.assert_allclose(obs, [2, 5, 8, 5, 5, 3, 5, 7, 1])
    obs, _ = env.reset(options=open_scenario)
    np.testing.assert_allclose(obs, [1, 1, 8, 2, 0, 0, 0, 0, 0])
    assert set(info) >= {"is_goal_reached", "collision", "distance"}


def test_step_moves_and_clips_to_square():
    env = ReachAvoidEnv()
    env.reset(options={"agent": (0.5, 9.5), "goal": (8.0, 5.0), "obstacle": None})
    obs, *_ = env.step(np.array([-1.0, 1.0], dtype=np.float32))
    np.testing.assert_allclose(obs[:2], [0.0, 10.0])
    obs, *_ = env.step(np.array([3.0, -0.25], dtype=np.float32))  # action clipped to [-1, 1]
    np.testing.assert_allclose(obs[:2], [1.0, 9.75])


def test_collision_keeps_position_and_touching_counts(blocked_scenario):
    env = ReachAvoidEnv(reward="dense")
    env.reset(options={"agent": (4.0, 5.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))})
    obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))  # ends exactly on the wall
    assert info["collision"] and not terminated
    np.testing.assert_allclose(obs[:2], [4.0, 5.0])
    assert reward == pytest.approx(-1.0 - 2.0)  # step penalty + collision penalty, no distance change
    # Touching an endpoint counts too.
    env.reset(options={"agent": (4.0, 8.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))})
    _, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    assert info["collision"]
    # Passing beside the wall is free.
    env.reset(options={"agent": (4.0, 8.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))})
    obs, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not info["collision"]
    np.testing.assert_allclose(obs[:2], [5.0, 8.0])


def test_segments_intersect_cases():
    p = np.array
    assert segments_intersect(p([0, 0]), p([2, 2]), p([0, 2]), p([2, 0]))
    assert segments_intersect(p([0, 0]), p([1, 0]), p([1, 0]), p([1, 5]))  # endpoint touch
    assert segments_intersect(p([0, 0]), p([2, 0]), p([1, 0]), p([3, 0]))  # collinear overlap
    assert not segments_intersect(p([0, 0]), p([1, 0]), p([2, 0]), p([3, 0]))  # collinear, apart
    assert not segments_intersect(p([0, 0]), p([1, 1]), p([0, 1]), p([0.4, 0.6]))


@pytest.mark.parametrize("epsilon", [0.02, 0.2])
def test_epsilon_and_sparse_reward(epsilon):
    env = ReachAvoidEnv(epsilon=epsilon, reward="sparse")
    goal = np.array([6.0, 5.0])
    # Land just outside, then just inside the epsilon ball.
    env.reset(options={"agent": (5.0, 5.0), "goal": tuple(goal), "obstacle": None})
    _, r, terminated, _, info = env.step(np.array([1.0 - 1.5 * epsilon, 0.0]))
    assert (r, terminated, info["is_goal_reached"]) == (-1.0, False, False)
    _, r, terminated, _, info = env.step(np.array([epsilon, 0.0]))
    assert (r, terminated, info["is_goal_reached"]) == (500.0, True, True)
    assert info["distance"] == pytest.approx(0.5 * epsilon)


def test_dense_reward_to_the_number():
    env = ReachAvoidEnv(epsilon=0.2, reward="dense")
    env.reset(options={"agent": (1.0, 1.0), "goal": (4.0, 5.0), "obstacle": None})
    _, r, *_ = env.step(np.array([1.0, 1.0]))  # distance 5 -> sqrt(4 + 9)
    assert r == pytest.approx(-1.0 + 2.0 * (5.0 - np.sqrt(13.0)))
    env.reset(options={"agent": (3.5, 5.0), "goal": (4.0, 5.0), "obstacle": None})
    _, r, terminated, *_ = env.step(np.array([0.5, 0.0]))  # reaches the goal: 500 + 2 * 0.5
    assert terminated and r == pytest.approx(500.0 + 1.0)


def test_truncation_at_100_steps(blocked_scenario):
    env = make(epsilon=0.02)
    env.reset(options=blocked_scenario)
    for t in range(1, 101):
        _, _, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated
        assert truncated == (t == 100)


def test_reset_options_are_validated():
    env = ReachAvoidEnv()
    with pytest.raises(ValueError, match="'agent'"):
        env.reset(options={"agent": (11.0, 1.0)})
    with pytest.raises(ValueError, match="'goal'"):
        env.reset(options={"goal": (5.0, float("nan"))})
    with pytest.raises(ValueError, match="'obstacle'"):
        env.reset(options={"obstacle": ((1, 1), (2, 2), (3, 3))})
    with pytest.raises(ValueError, match="'obstacle'"):
        env.reset(options={"obstacle": ((1, 1), (2, -2))})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"start": (1, 1)})


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": -1}, "epsilon"),
        ({"reward": "shaped"}, "reward"),
        ({"obstacle_prob": 1.5}, "obstacle_prob"),
        ({"obstacle_length": (3, 1)}, "obstacle_length"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_constructor_arguments(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ReachAvoidEnv(**kwargs)


def test_nan_action_raises():
    env = ReachAvoidEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))


def test_starting_state_distribution():
    env = ReachAvoidEnv()
    with_obstacle = 0
    for seed in range(300):
        obs, _ = env.reset(seed=seed)
        assert 0 <= obs[0] < 5 and obs[2] > 5
        with_obstacle += int(obs[8])
    assert 0.9 < with_obstacle / 300 <= 1.0


def test_seeded_rollouts_are_identical():
    def rollout(seed):
        env = make(epsilon=0.02, reward="dense")
        env.action_space.seed(seed)
        out = [env.reset(seed=seed)[0]]
        for _ in range(30):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, r))
            if term or trunc:
                out.append(env.reset()[0])
        return np.concatenate(out)

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.array_equal(rollout(7), rollout(8))


def test_scenario_roundtrip():
    env = ReachAvoidEnv()
    first, _ = env.reset(seed=3)
    env.step(np.array([0.3, 0.3]))
    scenario = env.get_scenario()
    again, _ = ReachAvoidEnv().reset(options=scenario)
    np.testing.assert_array_equal(first, again)


def test_render_rgb_array(blocked_scenario):
    env = ReachAvoidEnv(render_mode="rgb_array")
    env.reset(options=blocked_scenario)
    env.step(np.array([1.0, 0.0]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    red = (frame[..., 0] > 200) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
    assert red.sum() > 50  # the obstacle is drawn in red


def test_the_mountain_car_task_flies_the_energy_pumping_rule_to_the_flag():
    """Issue 39's further system: Gymnasium's MountainCarContinuous-v0, unchanged, with the literature's energy
    pumping (push in the direction of motion), which reaches the flag from every start; bad options name the field."""
    from shadowrl.evaluation import ScenarioEvaluator, make_test_set
    from shadowrl.shadow.combined import baseline_policy
    from shadowrl.tasks import get

    task = get("mountain_car")
    pilot = task.baseline({})
    np.testing.assert_array_equal(pilot(np.array([[-0.5, 0.0], [-0.5, 0.01], [-0.5, -0.01]])), [[1.0], [1.0], [-1.0]])
    env_fn = task.env_factory({})
    evaluator = ScenarioEvaluator(env_fn, make_test_set(env_fn, 5, seed_offset=2_000_000), task.outcomes)
    results = evaluator.run(baseline_policy(pilot, -np.ones(1), np.ones(1)))
    evaluator.close()
    assert results.goal_reached.all() and (results.lengths < 200).all()
    np.testing.assert_allclose(results.returns, 100 - 0.1 * results.lengths, atol=1e-4)  # full force costs 0.1 a step
    for bad in ({"force": 0.0}, {"force": 1.5}, {"force": True}, {"gravity": 1.0}):
        with pytest.raises(ValueError, match="force|gravity"):
            task.options(bad)
