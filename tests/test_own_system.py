"""The README's bring-your-own-system example: shadow mode on an env and controller it has never seen."""

import gymnasium as gym
import numpy as np
from stable_baselines3 import DDPG, SAC

from shadowrl import CombinedPolicy, ShadowDDPG, TTrain, make_shadow_env


def controller(obs):
    cos, sin, speed = obs[:, 0], obs[:, 1], obs[:, 2]
    return np.clip(-2.0 * np.arctan2(sin, cos) - 0.5 * speed, -2.0, 2.0)[:, None]


def small():  # fresh dicts: SB3's SAC writes into policy_kwargs
    return {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}, "seed": 0}


def test_q_switch_on_pendulum():
    env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="q", t_train=TTrain("uniform", 0, 20))
    kwargs = small()
    kwargs["policy_kwargs"]["n_critics"] = 2
    model = ShadowDDPG("MlpPolicy", env, baseline=controller, q_bootstrap="switch", q_reduction="min", **kwargs)
    model.learn(300)
    obs = np.stack([env.observation_space.sample() for _ in range(5)])
    action, agent_acted = CombinedPolicy(model).predict(obs)
    assert action.shape == (5, 1) and agent_acted.dtype == bool
    assert np.all(np.abs(action) <= 2.0)  # Pendulum's bounds, not [-1, 1]: scaling is respected
    base = obs[~agent_acted]
    np.testing.assert_allclose(action[~agent_acted], controller(base), atol=1e-6)


def test_agent_switch_on_pendulum_with_sac():
    env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="agent", eta=0.5, lam=2.0)
    assert env.action_space.shape == (2,)
    model = SAC("MlpPolicy", env, **small()).learn(200)
    obs = np.stack([env.observation_space.sample() for _ in range(4)])
    action, agent_acted = CombinedPolicy(model, baseline=controller, switch="agent", eta=0.5).predict(obs)
    assert action.shape == (4, 1) and agent_acted.shape == (4,)
    model = DDPG("MlpPolicy", env, **small()).learn(100)
    assert CombinedPolicy(model, baseline=controller, switch="agent").predict(obs)[0].shape == (4, 1)
