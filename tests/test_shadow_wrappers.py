import gymnasium as gym
import numpy as np
import pytest

import shadowrl
from shadowrl import AgentDecisionWrapper, BaselinePrefix, TTrain, go_to_goal
from shadowrl.tasks.reach_avoid.env import ReachAvoidEnv


def test_t_train_distributions():
    rng = np.random.default_rng(0)
    assert {TTrain("uniform", 2, 4).sample(rng) for _ in range(200)} == {2, 3, 4}
    assert TTrain("none").sample(rng) == 0
    g = [TTrain("geometric", 0, 30, p=0.5).sample(rng) for _ in range(2000)]
    assert max(g) <= 30 and np.mean(g) == pytest.approx(1.0, abs=0.15)
    for bad, field in [({"dist": "poisson"}, "dist"), ({"low": 5, "high": 2}, "low"), ({"p": 0.0}, "p"), ({"low": 1.5}, "integers")]:
        with pytest.raises(ValueError, match=field):
            TTrain(**bad)


def test_prefix_runs_baseline_and_reports(blocked_scenario):
    env = BaselinePrefix(gym.make(shadowrl.ENV_ID), go_to_goal, TTrain("uniform", 5, 5))
    obs, info = env.reset(seed=0, options=blocked_scenario)
    assert info["t_train"] == 5 and info["prefix_length"] == 5
    assert info["prefix_return"] == -5.0 and info["scenario"] == {**blocked_scenario, "agent": (2.0, 5.0)}
    np.testing.assert_allclose(obs[:2], [4.0, 5.0])  # two free steps, then stuck at the wall
    assert env.unwrapped._path.__len__() == 6  # the prefix steps went through the env
    for t in range(1, 96):
        obs, r, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        assert trunc == (t == 95)
    assert trunc and info["shadow_episode"]["prefix_return"] == -5.0  # horizon counts the prefix


def test_episode_ending_in_prefix_is_replaced(open_scenario):
    env = BaselinePrefix(gym.make(shadowrl.ENV_ID), go_to_goal, TTrain("uniform", 50, 50))
    _, info = env.reset(seed=0, options=open_scenario)  # baseline reaches the goal in 7 < 50 steps
    assert info["prefix_only_episodes"] == 1 and info["t_train"] == 0  # same scenario, no prefix
    obs, info = env.reset(seed=1)
    assert info["prefix_only_episodes"] >= 1 and info["prefix_length"] == info["t_train"]


def test_agent_decision_switching_and_penalty(open_scenario):
    env = AgentDecisionWrapper(ReachAvoidEnv(reward="sparse"), go_to_goal, eta=0.5, lam=2.0)
    assert env.action_space.shape == (3,)
    env.reset(options=open_scenario)
    # a_decision = (0.2 + 1) / 2 = 0.6 > 0.5: the agent's action runs.
    obs, r, _, _, info = env.step(np.array([0.0, 1.0, 0.2], dtype=np.float32))
    assert info["agent_acted"] and info["a_decision"] == pytest.approx(0.6)
    np.testing.assert_allclose(obs[:2], [1.0, 2.0])
    np.testing.assert_allclose(info["baseline_action"], [1.0, 1.0])
    assert r == pytest.approx(-1.0 - 2.0 * 1.0)  # ||(0,1) - (1,1)|| = 1
    # a_decision = 0.5 is not > eta: the baseline acts, the penalty still applies.
    obs, r, _, _, info = env.step(np.array([-1.0, -1.0, 0.0], dtype=np.float32))
    assert not info["agent_acted"]
    np.testing.assert_allclose(obs[:2], [2.0, 2.0])  # baseline from (1, 2) to goal (8, 2): (1, 0)
    assert r == pytest.approx(-1.0 - 2.0 * np.sqrt(2.0**2 + 1.0**2))  # ||(-1,-1) - (1,0)||


@pytest.mark.parametrize("eta, lam, field", [(1.5, 0.0, "eta"), (-0.1, 0.0, "eta"), (0.5, -1.0, "lam"), (0.5, float("nan"), "lam")])
def test_agent_decision_bad_arguments(eta, lam, field):
    with pytest.raises(ValueError, match=field):
        AgentDecisionWrapper(ReachAvoidEnv(), go_to_goal, eta=eta, lam=lam)


def test_agent_decision_nan_action(open_scenario):
    env = AgentDecisionWrapper(ReachAvoidEnv(), go_to_goal)
    env.reset(options=open_scenario)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.nan, 1.0]))


def test_make_shadow_env_rejects_unknown_switch():
    with pytest.raises(ValueError, match="switch"):
        shadowrl.make_shadow_env(ReachAvoidEnv(), go_to_goal, switch="both")


def test_agent_decision_env_passes_check_env():
    from stable_baselines3.common.env_checker import check_env

    check_env(AgentDecisionWrapper(ReachAvoidEnv(), go_to_goal), warn=True)


def test_labelled_baseline_transitions_enter_the_buffer_as_the_baselines_decision():
    """Reading 2 of issue 12: prefix steps stored as (a^b, a_decision = 0), beside the agent's own steps."""
    from shadowrl.experiments import registry
    from shadowrl.experiments.train import build_model, training_env

    config = registry.get("agent_decision_dense_eps02").replace(
        store_prefix=True, total_steps=200, learning_starts=50, batch_size=16, net_arch=(16, 16), t_train={"dist": "uniform", "low": 5, "high": 5}
    )
    env = training_env(config)
    model = build_model(config, 0, env)
    model.learn(200)
    size = model.replay_buffer.size()
    assert size > 200  # every episode added its 5 prefix steps
    actions = model.replay_buffer.actions[:size, 0]
    labelled = actions[np.isclose(actions[:, 2], -1.0)]
    assert len(labelled) >= size - 200
    # the agent part of a labelled transition is the baseline's action (go-to-goal steps are in [-1, 1], mostly saturated)
    assert np.all(np.abs(labelled[:, :2]) <= 1.0 + 1e-6)
