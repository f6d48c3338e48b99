"""Gymnasium's ``Pendulum-v1`` flown by a torque-limited PD controller: a conventional controller on a system
this package did not design, cheap enough for the suite.

The PD law ``u = clip(-k_p * θ - k_d * θ̇, -2, 2)`` holds the pendulum up from near the top, but its torque
limit cannot swing it up from below, so π^b returns about -1,100 over Gymnasium's random starts, and an agent
has room to improve on it. The library's own-system example (README) uses this pair.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from shadowrl.controllers import ValueEquality
from shadowrl.scenarios import SeededReset
from shadowrl.tasks.base import Task

MAX_TORQUE = 2.0
OPTIONS: dict[str, Any] = {"g": 10.0, "k_p": 2.0, "k_d": 0.5}
"""Gravity (Gymnasium's default) and the PD gains."""


class PendulumPD(ValueEquality):
    """``u = clip(-k_p * θ - k_d * θ̇, -2, 2)`` from Pendulum's observation ``(cos θ, sin θ, θ̇)``, batched."""

    def __init__(self, k_p: float = 2.0, k_d: float = 0.5) -> None:
        self.k_p, self.k_d = float(k_p), float(k_d)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        angle = np.arctan2(obs[:, 1], obs[:, 0])
        return np.clip(-self.k_p * angle - self.k_d * obs[:, 2], -MAX_TORQUE, MAX_TORQUE)[:, None]

    def __repr__(self) -> str:
        return f"PendulumPD(k_p={self.k_p:g}, k_d={self.k_d:g})"


def _check(options: Mapping[str, Any]) -> None:
    for name in OPTIONS:
        value = options[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise ValueError(f"option {name!r} must be a finite number, got {value!r}")
    if not options["g"] > 0:
        raise ValueError(f"option 'g' must be > 0, got {options['g']!r}")
    if options["k_p"] < 0 or options["k_d"] < 0:
        raise ValueError(f"options 'k_p' and 'k_d' must be >= 0, got {options['k_p']!r} and {options['k_d']!r}")


def make_env(options: Mapping[str, Any]) -> gym.Env:
    return SeededReset(gym.make("Pendulum-v1", g=float(options["g"])))


TASK = Task(
    name="pendulum",
    description="Gymnasium's Pendulum-v1 with a torque-limited PD controller (cannot swing up)",
    defaults=OPTIONS,
    make_env=make_env,
    make_baseline=lambda options: PendulumPD(options["k_p"], options["k_d"]),
    check=_check,
    success=None,  # Pendulum has no goal: its evaluation reports return only, never a goal rate
    failure=None,
    metrics={"return_mean": "mean return over the test episodes (200 steps each; 0 is the best)"},
)
