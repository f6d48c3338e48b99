"""Gymnasium's ``MountainCarContinuous-v0`` flown by the energy-pumping rule: a system where a simple controller is
near-optimal and the reward comes late (issue 39's further system, picked here and tuned by nobody here).

The car must rock out of a valley to the flag; each step costs ``0.1 * u²`` and the flag pays 100. The classic
hand-coded controller of the Mountain Car literature pumps energy into the swing by pushing in the direction of
motion, ``u = force * sign(v)`` (``+force`` at rest). At Gymnasium's full force it reaches the flag from every start
in about 105 steps, for a return of about 89; a gentler push costs less fuel (``force=0.5``: about 96), so an agent
has a little room to gain and much to lose: an agent that stops pushing never sees the flag again.

Metrics: *goal* is the flag (the episode terminates), a *time-out* the 999-step limit; there is no failure signal.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from shadowrl.controllers import ValueEquality
from shadowrl.scenarios import SeededReset
from shadowrl.tasks.base import Task

OPTIONS: dict[str, Any] = {"force": 1.0}
"""The controller's push, a share of Gymnasium's maximum force (1.0: the full push)."""


class EnergyPumping(ValueEquality):
    """``u = force * sign(v)``, ``+force`` at rest, from Mountain Car's observation ``(position, velocity)``, batched."""

    def __init__(self, force: float = 1.0) -> None:
        self.force = float(force)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        velocity = np.asarray(obs, dtype=np.float64)[:, 1]
        return np.where(velocity >= 0.0, self.force, -self.force)[:, None]

    def __repr__(self) -> str:
        return f"EnergyPumping(force={self.force:g})"


class ReachedFlag(gym.Wrapper):
    """Adds ``is_success`` to ``info``: the episode terminated, which in Mountain Car means the car reached the flag."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "is_success": bool(terminated)}


def _check(options: Mapping[str, Any]) -> None:
    force = options["force"]
    if isinstance(force, bool) or not isinstance(force, (int, float)) or not 0.0 < force <= 1.0:
        raise ValueError(f"option 'force' must be a number in (0, 1] (a share of the env's maximum force), got {force!r}")


def make_env(options: Mapping[str, Any]) -> gym.Env:
    return SeededReset(ReachedFlag(gym.make("MountainCarContinuous-v0")))


TASK = Task(
    name="mountain_car",
    description="Gymnasium's MountainCarContinuous-v0 with the energy-pumping controller (near-optimal, late reward)",
    defaults=OPTIONS,
    make_env=make_env,
    make_baseline=lambda options: EnergyPumping(options["force"]),
    check=_check,
    failure=None,
    metrics={
        "return_mean": "mean test return (100 at the flag, minus 0.1 u² per step)",
        "goal_rate": "share of test episodes that reach the flag within 999 steps",
    },
)
