"""Residual RL: the agent learns a correction added to the baseline's action.

Johannink et al. (2019) and Silver et al. (2018): ``a = clip(a^b + a^r)``. A plain Gymnasium wrapper,
so any SB3 algorithm learns the residual unchanged; the deployed policy is the sum, see
:func:`residual_policy`. As in Silver et al., the residual starts at zero (:func:`zero_residual`), so the
first policy the system runs is the baseline itself.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from shadowrl.controllers import ControllerLike, act


class ResidualWrapper(gym.Wrapper):
    """The agent's action is a residual ``a^r`` in the env's action space; the env runs ``clip(a^b + scale * a^r)``.

    ``info`` gains ``agent_acted`` (True: the agent always contributes), ``baseline_action``,
    ``residual`` and ``executed_action``.

    :param env: environment with a 1-D Box action space
    :param controller: batched baseline ``obs -> action``
    :param scale: how much of the action range the residual may move, > 0
    """

    def __init__(self, env: gym.Env, controller: ControllerLike, scale: float = 1.0) -> None:
        super().__init__(env)
        if not isinstance(env.action_space, spaces.Box) or len(env.action_space.shape) != 1:
            raise ValueError(f"ResidualWrapper needs a 1-D Box action space, got {env.action_space}")
        if not (isinstance(scale, (int, float)) and np.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be a finite number > 0, got {scale!r}")
        self.controller, self.scale = controller, float(scale)
        self._low, self._high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)
        self._last_obs: Optional[np.ndarray] = None

    def compose(self, obs: np.ndarray, residual: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(executed action, baseline action) for (batched) observations and residuals."""
        base = np.clip(act(self.controller, obs), self._low, self._high)
        return np.clip(base + self.scale * np.asarray(residual, dtype=np.float64), self._low, self._high), base

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._last_obs = obs
        return obs, info

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        residual = np.clip(np.asarray(action, dtype=np.float64), self._low, self._high)
        executed, base = self.compose(self._last_obs, residual)
        obs, reward, terminated, truncated, info = self.env.step(executed.astype(self.env.action_space.dtype))
        self._last_obs = obs
        info = dict(info)
        info.update(agent_acted=True, baseline_action=base, residual=residual, executed_action=executed)
        return obs, reward, terminated, truncated, info


def residual_policy(model: Any, controller: ControllerLike, low: np.ndarray, high: np.ndarray, scale: float = 1.0) -> Callable:
    """The deployed residual policy ``obs -> (clip(a^b + scale * a^r), agent_acted)``, batched, deterministic."""

    def policy(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        residual, _ = model.predict(obs, deterministic=True)
        base = np.clip(act(controller, obs), low, high)
        action = np.clip(base + scale * np.clip(np.asarray(residual, dtype=np.float64), low, high), low, high)
        return action, np.ones(action.shape[:-1], dtype=bool)

    return policy


def zero_residual(model: Any) -> None:
    """Start the residual at zero (Silver et al. 2018, "Residual Policy Learning"), so that the untrained
    agent runs the baseline unchanged: the last linear layer of a DDPG/TD3 actor, and of its target, gets
    zero weights and bias. Its gradient is not zero (it is the hidden activations times the critic's), so
    the residual still learns."""
    import torch

    actors = [getattr(model, "actor", None), getattr(model, "actor_target", None)]
    if not all(hasattr(a, "mu") for a in actors):
        raise ValueError(f"residual_init 'zero' needs a DDPG or TD3 actor (with .mu and a target), got {type(model).__name__}")
    for actor in actors:
        last = [m for m in actor.mu.modules() if isinstance(m, torch.nn.Linear)][-1]
        with torch.no_grad():
            last.weight.zero_()
            last.bias.zero_()
