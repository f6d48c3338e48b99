"""Evaluation protocol: a fixed, seeded test set and lock-step rollouts of pi^a, pi^b and pi^c.

Any env works whose ``unwrapped`` has ``get_scenario()`` returning ``reset`` options that replay
the episode start (``ReachAvoidEnv`` does), or that is wrapped in :class:`shadowrl.scenarios.SeededReset`
(any Gymnasium env). Policies have the interface
``policy(obs_batch) -> (actions, agent_acted)`` of :class:`shadowrl.CombinedPolicy`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Optional, Sequence

import gymnasium as gym
import numpy as np

from shadowrl.scenarios import has_scenarios, scenario_of
from shadowrl.shadow.combined import PolicyFn

EnvFactory = Callable[[], gym.Env]
TEST_SEED_OFFSET = 1_000_000
"""Test scenario ``i`` is drawn by ``reset(seed=TEST_SEED_OFFSET + i)``; training seeds stay far below."""


def make_test_set(env_fn: EnvFactory, n: int = 100, seed_offset: int = TEST_SEED_OFFSET) -> list[dict[str, Any]]:
    """The fixed test scenarios: the same for every run, drawn from seeds no training run uses."""
    if n < 1:
        raise ValueError(f"test-set size n must be >= 1, got {n}")
    env = env_fn()
    if not has_scenarios(env):
        raise ValueError(
            f"{type(env.unwrapped).__name__} has no get_scenario(); the test set needs it (wrap a Gymnasium env in shadowrl.scenarios.SeededReset)"
        )
    scenarios = []
    for i in range(n):
        env.reset(seed=seed_offset + i)
        scenarios.append(scenario_of(env))
    env.close()
    return scenarios


@dataclass(frozen=True)
class Outcomes:
    """Which ``info`` keys say how an episode went, as the task names them (``Task.outcomes``): ``success`` on the
    last step (reach-avoid: the goal; the lander: a landing), ``failure`` on any step (reach-avoid: a blocked move; the
    lander: a crash) and ``distance`` to the goal where there is one. The result columns keep their generic names
    (``goal_rate``, ``collision_rate``, :mod:`shadowrl.columns`), so every shipped CSV stays readable; what each
    means on a task is the task's ``metrics``."""

    success: Optional[str] = "is_success"
    """``None``: the system has no success signal, and the evaluation reports return and failures only, no goal rate
    (an episode that merely ended is not a success)."""
    failure: Optional[str] = "collision"
    """``None``: no failure signal (the failure counts stay 0)."""
    distance: str = "distance"


@dataclass
class EpisodeResults:
    """Per-scenario results of one policy on a list of scenarios."""

    returns: np.ndarray
    lengths: np.ndarray
    goal_reached: np.ndarray
    collisions: np.ndarray
    agent_steps: np.ndarray
    start_distance: np.ndarray
    final_distance: np.ndarray
    has_success: bool = True
    """False where the task has no success signal: :meth:`summary` then has no ``goal_rate``."""

    def summary(self) -> dict[str, float]:
        """The numbers written to ``eval.csv`` (see :mod:`shadowrl.columns`); no ``goal_rate`` without a success signal."""
        goal = {"goal_rate": float(np.mean(self.goal_reached))} if self.has_success else {}
        return {
            "return_mean": float(np.mean(self.returns)),
            "return_std": float(np.std(self.returns)),
            **goal,
            "collision_rate": float(np.mean(self.collisions > 0)),
            "agent_share": float(np.sum(self.agent_steps) / max(1, np.sum(self.lengths))),
            "start_distance": float(np.mean(self.start_distance)),
            "final_distance": float(np.mean(self.final_distance)),
            "episodes": float(len(self.returns)),
        }


class ScenarioEvaluator:
    """Runs policies on a fixed list of scenarios, all episodes in lock-step with batched policy calls."""

    def __init__(self, env_fn: EnvFactory, scenarios: Sequence[dict[str, Any]], outcomes: Outcomes = Outcomes()) -> None:
        if len(scenarios) == 0:
            raise ValueError("scenarios must not be empty")
        self.outcomes = outcomes
        self.scenarios = list(scenarios)
        self.envs = [env_fn() for _ in self.scenarios]

    def run(self, policy: PolicyFn) -> EpisodeResults:
        n, keys = len(self.envs), self.outcomes
        resets = [env.reset(options=s) for env, s in zip(self.envs, self.scenarios)]
        obs = np.stack([o for o, _ in resets])
        start_distance = np.array([float(info.get(keys.distance, np.nan)) for _, info in resets])
        final_distance = start_distance.copy()
        returns, lengths = np.zeros(n), np.zeros(n, dtype=int)
        goal, collisions, agent_steps = np.zeros(n, dtype=bool), np.zeros(n, dtype=int), np.zeros(n, dtype=int)
        active = np.ones(n, dtype=bool)
        while active.any():
            idx = np.flatnonzero(active)
            actions, acted = policy(obs[idx])
            for j, i in enumerate(idx):
                o, r, terminated, truncated, info = self.envs[i].step(actions[j])
                obs[i] = o
                returns[i] += r
                lengths[i] += 1
                agent_steps[i] += int(bool(acted[j]))
                collisions[i] += int(keys.failure is not None and bool(info.get(keys.failure, False)))
                final_distance[i] = float(info.get(keys.distance, np.nan))
                if terminated or truncated:
                    goal[i] = keys.success is not None and bool(info.get(keys.success, False))
                    active[i] = False
        return EpisodeResults(returns, lengths, goal, collisions, agent_steps, start_distance, final_distance, has_success=keys.success is not None)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def episode_outcome(
    env: gym.Env,
    policy: PolicyFn,
    options: Optional[dict[str, Any]] = None,
    rng_state: Optional[Mapping[str, Any]] = None,
    outcomes: Outcomes = Outcomes(),
) -> dict[str, float]:
    """One episode of ``policy`` from the scenario ``options`` (e.g. the baseline's counterfactual): its
    ``return``, ``goal_reached`` (the last step's success, :class:`Outcomes`) and ``collisions`` (steps that failed).

    ``rng_state`` (a ``bit_generator.state``) is put into the env's ``np_random`` after the reset, for an env that
    draws from it while it steps: a training episode's counterfactual then flies in that episode's noise
    (:class:`shadowrl.shadow.prefix.BaselinePrefix` records it as ``rng_state``).
    """
    obs, _ = env.reset(options=options)
    if rng_state is not None:
        env.np_random.bit_generator.state = dict(rng_state)
    total, collisions, done, info = 0.0, 0, False, {}
    while not done:
        action, _ = policy(obs[None])
        obs, r, terminated, truncated, info = env.step(action[0])
        total += float(r)
        collisions += int(outcomes.failure is not None and bool(info.get(outcomes.failure, False)))
        done = terminated or truncated
    return {"return": total, "goal_reached": int(outcomes.success is not None and bool(info.get(outcomes.success, False))), "collisions": collisions}
