"""Baseline controllers: the conventional policy that shadow mode trains beside.

A controller is any callable ``obs -> action`` that is *batched over a leading axis*:
``(n, obs_dim) -> (n, act_dim)``. It sees the environment's raw observation (never a normalised
one). Users plug in their own controller; the shadow-mode parts know nothing else about it.
"""

from __future__ import annotations

from typing import Callable, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """A batched baseline policy ``(n, obs_dim) -> (n, act_dim)``."""

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


ControllerLike = Callable[[np.ndarray], np.ndarray]


def act(controller: ControllerLike, obs: np.ndarray) -> np.ndarray:
    """Call a batched controller on one observation or a batch; the result has the same batching.

    Raises ``ValueError`` if the controller returns a non-finite action, so a broken baseline is
    caught where it happens rather than deep inside the environment.
    """
    obs = np.asarray(obs)
    single = obs.ndim == 1
    actions = np.asarray(controller(obs[None] if single else obs), dtype=np.float64)
    if actions.ndim != 2 or actions.shape[0] != (1 if single else obs.shape[0]):
        raise ValueError(
            f"controller must map a batch (n, obs_dim) to actions (n, act_dim); got output shape {actions.shape} "
            f"for input shape {(1,) + obs.shape if single else obs.shape}"
        )
    if not np.all(np.isfinite(actions)):
        raise ValueError("controller returned a non-finite action")
    return actions[0] if single else actions


class GoToGoal:
    """Step straight at the goal with the largest step per coordinate that does not overshoot.

    ``a_b = clip(goal - pos, -max_step, max_step)``. Optimal without an obstacle; it gets stuck
    behind one, because it never steps sideways. Works from the observation alone.

    :param agent_slice: where the agent position stands in the observation
    :param goal_slice: where the goal position stands in the observation
    :param max_step: largest step per coordinate (the action bound)
    """

    def __init__(self, agent_slice: slice = slice(0, 2), goal_slice: slice = slice(2, 4), max_step: float = 1.0) -> None:
        if not max_step > 0:
            raise ValueError(f"max_step must be > 0, got {max_step!r}")
        self.agent_slice = agent_slice
        self.goal_slice = goal_slice
        self.max_step = float(max_step)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        return np.clip(obs[:, self.goal_slice] - obs[:, self.agent_slice], -self.max_step, self.max_step)

    def __repr__(self) -> str:
        return f"GoToGoal(max_step={self.max_step})"


go_to_goal = GoToGoal()
