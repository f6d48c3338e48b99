"""Jump-start RL (Uchendu et al., ICML 2023) on SB3, with our baseline as the guide policy.

The guide acts for the first ``h`` steps of every episode, then the exploration policy (the agent).
Here the guide's steps are a :class:`shadowrl.BaselinePrefix` of length ``h`` whose transitions go
into the replay buffer (:class:`JumpStartDDPG`), as in JSRL where all collected data trains the
agent. Two horizon schedules, as in the paper:

- *curriculum*: ``h`` starts at ``H`` and steps down through ``n_stages`` values to 0; it moves one
  stage down whenever the jump-start policy's evaluation return stays within ``tolerance`` of the
  best seen so far (:class:`JumpStartCurriculum`);
- *random*: ``h ~ U{0..H}`` for every episode (a uniform prefix, stored).

The deployed policy is the agent alone (``h = 0``). The PyPI package ``jsrl`` (steventango/jumpstart-rl)
was not used: it evaluates on the training env (which resets the episode being collected), needs
``DummyVecEnv.buf_dones``, requires ``stable-baselines3[extra]`` and a guide that is an SB3 policy,
and its random schedule draws from NumPy's global generator; see docs/decisions.md.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Optional, Sequence

import numpy as np
from stable_baselines3 import DDPG, TD3
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl.controllers import ControllerLike, act
from shadowrl.shadow.prefix import TTrain, store_prefix_transitions


class _LearnsFromTheGuide:
    """Puts the prefix transitions of every episode into the buffer too (the training env must be wrapped in
    ``BaselinePrefix(..., record=True)``). Mixed into an SB3 off-policy algorithm."""

    def _store_transition(
        self, replay_buffer: Any, buffer_action: np.ndarray, new_obs: Any, reward: np.ndarray, dones: np.ndarray, infos: list
    ) -> None:
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[misc]
        store_prefix_transitions(self, replay_buffer, dones)


class JumpStartDDPG(_LearnsFromTheGuide, DDPG):
    """DDPG that also learns from the guide's steps: the prefix transitions of every episode go into its buffer.

    The training env must be wrapped in ``BaselinePrefix(..., record=True)``.
    """


class JumpStartTD3(_LearnsFromTheGuide, TD3):
    """TD3 that also learns from the guide's steps, as :class:`JumpStartDDPG` (the lunar-lander study's family)."""


JUMP_START_ALGOS = {"ddpg": JumpStartDDPG, "td3": JumpStartTD3}


def horizons(max_horizon: int, n_stages: int) -> list[int]:
    """The curriculum's guide horizons, from ``max_horizon`` down to 0 in ``n_stages`` steps."""
    if not (isinstance(max_horizon, int) and max_horizon >= 1 and isinstance(n_stages, int) and n_stages >= 1):
        raise ValueError(f"jump-start curriculum needs max_horizon >= 1 and n_stages >= 1, got {max_horizon!r}, {n_stages!r}")
    return sorted({int(round(h)) for h in np.linspace(max_horizon, 0, n_stages + 1)}, reverse=True)


def jump_start_return(model: Any, guide: ControllerLike, env_fn: Callable, scenarios: Sequence[dict], h: int) -> float:
    """Mean return of the jump-start policy: the guide for the first ``h`` steps, then the agent (deterministic)."""
    envs = [env_fn() for _ in scenarios]
    try:
        low, high = envs[0].action_space.low.astype(np.float64), envs[0].action_space.high.astype(np.float64)
        obs = np.stack([env.reset(options=s)[0] for env, s in zip(envs, scenarios)])
        returns, active, t = np.zeros(len(envs)), np.ones(len(envs), dtype=bool), 0
        while active.any():
            idx = np.flatnonzero(active)
            if t < h:
                actions = np.clip(act(guide, obs[idx]), low, high)
            else:
                actions = np.clip(np.asarray(model.predict(obs[idx], deterministic=True)[0], dtype=np.float64), low, high)
            for j, i in enumerate(idx):
                o, r, terminated, truncated, _ = envs[i].step(actions[j].astype(envs[i].action_space.dtype))
                obs[i], returns[i] = o, returns[i] + r
                active[i] = not (terminated or truncated)
            t += 1
        return float(returns.mean())
    finally:
        for env in envs:
            env.close()


class JumpStartCurriculum(BaseCallback):
    """The JSRL curriculum: every ``eval_every`` steps, evaluate the jump-start policy at the current ``h``
    on ``scenarios`` (not the test set), and move ``h`` one stage down when the return is within
    ``tolerance`` (relative) of the best so far. Writes ``timesteps, h, return, best, next_h`` to ``csv_path``:
    ``h`` is the horizon evaluated, ``next_h`` the one used from then on (the schedule, read back by
    :func:`shadowrl.report.comparison.curriculum_horizons`). Evaluations stop once ``h`` is 0.
    """

    def __init__(
        self,
        env_fn: Callable,
        scenarios: Sequence[dict],
        guide: ControllerLike,
        max_horizon: int,
        n_stages: int,
        tolerance: float,
        eval_every: int,
        csv_path: Optional[str] = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if not (isinstance(tolerance, (int, float)) and 0 <= tolerance <= 1):
            raise ValueError(f"jump-start tolerance must lie in [0, 1], got {tolerance!r}")
        if not (isinstance(eval_every, int) and eval_every >= 1):
            raise ValueError(f"eval_every must be an integer >= 1, got {eval_every!r}")
        self.env_fn, self.scenarios, self.guide = env_fn, list(scenarios), guide
        self.horizons = horizons(max_horizon, n_stages)
        self.stage, self.tolerance, self.eval_every, self.csv_path = 0, float(tolerance), eval_every, csv_path
        self.best = -np.inf
        self.history: list[dict[str, float]] = []

    @property
    def h(self) -> int:
        return self.horizons[self.stage]

    def _set_h(self) -> None:
        self.training_env.env_method("set_t_train", TTrain("uniform", self.h, self.h))

    resumed = False
    """Set on the copy a run's checkpoint loads (:mod:`shadowrl.experiments.checkpoint`): its file has its rows."""

    def _on_training_start(self) -> None:
        self._set_h()
        if self.csv_path and not self.resumed:
            os.makedirs(os.path.dirname(os.path.abspath(self.csv_path)), exist_ok=True)
            with open(self.csv_path, "w") as f:
                f.write("timesteps,h,return,best,next_h\n")

    def _on_step(self) -> bool:
        if self.num_timesteps % self.eval_every == 0 and self.stage < len(self.horizons) - 1:
            ret = jump_start_return(self.model, self.guide, self.env_fn, self.scenarios, self.h)
            row = {"timesteps": self.num_timesteps, "h": self.h, "return": ret, "best": max(self.best, ret)}
            if self.best == -np.inf or ret >= self.best - self.tolerance * abs(self.best):
                if self.best != -np.inf:
                    self.stage += 1
                    self._set_h()
            self.best = max(self.best, ret)
            row["next_h"] = self.h
            self.history.append(row)
            self.logger.record("jsrl/horizon", self.h)
            if self.csv_path:
                with open(self.csv_path, "a") as f:
                    f.write(f"{row['timesteps']},{row['h']},{row['return']:.6g},{row['best']:.6g},{row['next_h']}\n")
        return True
