"""The reach-avoid baseline: go straight at the goal, and get stuck behind the obstacle."""

from __future__ import annotations

import numpy as np

from shadowrl.controllers import ValueEquality


class GoToGoal(ValueEquality):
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
