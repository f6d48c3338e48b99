"""The paper's 2-D reach-avoid task (Sec. 5.1): its env, its go-to-goal baseline and its decision map.

The task's options are the env's arguments; ``reward`` and ``epsilon`` default to the paper's sparse
reward and ε = 0.02, the other options to the env's obstacle placement (docs/decisions.md).
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from shadowrl.tasks.base import Task
from shadowrl.tasks.reach_avoid.baseline import GoToGoal, go_to_goal
from shadowrl.tasks.reach_avoid.env import (
    REWARD_TYPES,
    ReachAvoidEnv,
    draw_scenario,
    segments_intersect,
)

ENV_ID = "shadowrl/ReachAvoid-v0"
"""Registered by ``import shadowrl`` with its time limit of 100 steps."""
MAX_EPISODE_STEPS = 100

OPTIONS: dict[str, Any] = {
    "reward": "sparse",
    "epsilon": 0.02,
    "obstacle_prob": 0.95,
    "obstacle_length": (1.0, 3.0),
    "obstacle_position": (0.3, 0.7),
    "obstacle_shift": 1.5,
    "obstacle_angle": float(np.pi / 6),
    "obstacle_clearance": 0.5,
}
"""The task's options and their defaults: the env's arguments, with the paper's sparse reward and ε = 0.02."""
LEGACY_FIELDS = ("reward", "epsilon")
"""Options that were ``ExperimentConfig`` fields before tasks existed; the config hash keeps them there."""


def register() -> None:
    from gymnasium.envs.registration import register as gym_register
    from gymnasium.envs.registration import registry

    if ENV_ID not in registry:
        gym_register(id=ENV_ID, entry_point="shadowrl.tasks.reach_avoid.env:ReachAvoidEnv", max_episode_steps=MAX_EPISODE_STEPS)


def make_env(options: Mapping[str, Any]) -> gym.Env:
    register()
    return gym.make(ENV_ID, **dict(options))


def _check(options: Mapping[str, Any]) -> None:
    ReachAvoidEnv(**dict(options))  # the env validates every argument, naming it; building one costs microseconds


TASK = Task(
    name="reach_avoid",
    description="the paper's 2-D reach-avoid task; go-to-goal baseline, stuck behind the obstacle",
    defaults=OPTIONS,
    make_env=make_env,
    make_baseline=lambda options: go_to_goal,
    check=_check,
    success="is_goal_reached",
    metrics={
        "goal_rate": "share of test episodes that reach the goal (||p - g|| <= ε)",
        "collision_rate": "share of test episodes with at least one move blocked by the obstacle",
    },
)

__all__ = ["ENV_ID", "GoToGoal", "REWARD_TYPES", "ReachAvoidEnv", "TASK", "draw_scenario", "go_to_goal", "segments_intersect"]
