"""What one run is made of, for the trainer and for the report alike: its envs, its baseline, its file names,
and the class its saved model loads with. Nothing here trains."""

from __future__ import annotations

from typing import Callable

import gymnasium as gym
from stable_baselines3 import DDPG, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

from shadowrl.controllers import ControllerLike
from shadowrl.experiments.config import ExperimentConfig

PLAIN_ALGOS = {"ddpg": DDPG, "td3": TD3, "sac": SAC, "ppo": PPO}
EVAL_CSV, TRAIN_CSV, MODEL_FILE, JSRL_CSV = "eval.csv", "train.csv", "model.zip", "jsrl.csv"
JSRL_EVAL_EPISODES, JSRL_EVAL_SEED_OFFSET = 20, 3_000_000
"""The jump-start curriculum's own evaluation episodes (the JSRL package's default count), disjoint from the test set."""


def env_factory(config: ExperimentConfig) -> Callable[[], gym.Env]:
    """Fresh envs of the config's task with its options (each with the task's time limit)."""
    return config.task_spec.env_factory(config.task_options)


def task_baseline(config: ExperimentConfig) -> ControllerLike:
    """The controller already running on the config's task (reach-avoid: go-to-goal)."""
    return config.task_spec.baseline(config.task_options)


def model_class(config: ExperimentConfig) -> type[BaseAlgorithm]:
    """The SB3 class that loads the config's saved ``model.zip`` (its policy class comes from the file)."""
    from shadowrl.shadow.agent_decision import AGENT_DECISION_ALGOS
    from shadowrl.shadow.q_switch import SHADOW_ALGOS

    if config.switch == "q":
        return SHADOW_ALGOS[config.algo]
    if config.switch == "agent" and config.algo in AGENT_DECISION_ALGOS:
        return AGENT_DECISION_ALGOS[config.algo]
    return PLAIN_ALGOS[config.algo]
