"""Gymnasium's ``LunarLanderContinuous-v3``, unchanged, flown by Gymnasium's own heuristic pilot (issue 27).

A system and a controller that nobody here wrote. The pilot (``gymnasium.envs.box2d.lunar_lander.heuristic``)
is a hand-tuned PD law written for calm air; in wind at Gymnasium's documented maximum it crashes often.

Metrics, all from the env's own signals (its ``step`` ends an episode in one of three ways):

- *landing*: the episode terminates with the lander at rest (``not lander.awake``), the +100 terminal reward;
- *crash*: the episode terminates because the body touched the ground (``game_over``) or left the screen
  (``|x| >= 1``), the -100 terminal reward, unless the lander is also at rest: Gymnasium then gives +100,
  and so does this count (the terminal reward replaces the step's shaping, so it is exactly ±100);
- *time-out*: the 1,000-step limit truncates it (neither).

:class:`LanderOutcome` puts these into ``info`` as ``is_success`` (landing) and ``crashed``, and the task names
them as its success and its failure (``TASK.outcomes``), so the package's evaluation counts landings and crashes in
its generic columns ``goal_rate`` (here the landing rate) and ``collision_rate`` (here the crash rate).
Needs Box2D: ``box2d==2.3.10`` has a wheel (``gymnasium[box2d]`` pulls ``box2d-py``, which does not build
here), and Gymnasium's box2d module imports ``pygame``; both are in the ``lunar`` extra.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, Mapping, Optional

import gymnasium as gym
import numpy as np

from shadowrl.controllers import ValueEquality
from shadowrl.scenarios import SeededReset
from shadowrl.tasks.base import Task

ENV_ID = "LunarLanderContinuous-v3"
OPTIONS: dict[str, Any] = {"enable_wind": True, "wind_power": 20.0, "turbulence_power": 2.0, "gravity": -10.0}
"""Wind at Gymnasium's documented maximum, default gravity. Calm air: ``enable_wind=False``."""
RANGES = {"wind_power": (0.0, 20.0), "turbulence_power": (0.0, 2.0)}
"""Gymnasium's documented ranges (it only warns outside them; here they are errors)."""
GRAVITY_RANGE = (-12.0, 0.0)
"""Gymnasium's bound on gravity, both ends open."""


class HeuristicPilot(ValueEquality):
    """Gymnasium's heuristic lander pilot as a batched controller ``(n, 8) -> (n, 2)``.

    ``batched=True`` (the default) runs the heuristic's own arithmetic on all rows at once, in float32 as
    Gymnasium does on one observation; ``tests/test_lunar_lander.py`` checks it against
    ``gymnasium.envs.box2d.lunar_lander.heuristic`` row by row, on observations of wind episodes with legs in
    contact and without. ``batched=False`` calls Gymnasium's function on each row. The Q switch's default rule
    asks the pilot for a whole minibatch at every gradient step, where the row loop cost 8 ms a call (256 rows).
    """

    _CONTINUOUS = SimpleNamespace(unwrapped=SimpleNamespace(continuous=True))

    def __init__(self, batched: bool = True) -> None:
        self.batched = bool(batched)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if not self.batched:
            from gymnasium.envs.box2d.lunar_lander import heuristic

            # each row as the env gave it (float32): the pilot computes exactly as in Gymnasium
            return np.stack([np.asarray(heuristic(self._CONTINUOUS, row), dtype=np.float64) for row in obs])
        s = np.asarray(obs, dtype=np.float32).reshape(-1, 8)
        angle_targ = np.clip(s[:, 0] * 0.5 + s[:, 2] * 1.0, -0.4, 0.4)  # more than 0.4 radians is bad
        hover_targ = 0.55 * np.abs(s[:, 0])  # target height proportional to the horizontal offset
        angle_todo = (angle_targ - s[:, 4]) * 0.5 - s[:, 5] * 1.0
        hover_todo = (hover_targ - s[:, 1]) * 0.5 - s[:, 3] * 0.5
        contact = (s[:, 6] != 0) | (s[:, 7] != 0)  # legs touch: only slow the fall
        hover_todo = np.where(contact, -s[:, 3] * 0.5, hover_todo)
        main = np.clip(hover_todo * 20 - 1, -1, 1)
        lateral = np.where(contact, 0.0, np.clip(-angle_todo * 20, -1, 1))
        return np.stack([main.astype(np.float64), lateral.astype(np.float64)], axis=1)

    def __repr__(self) -> str:
        return "HeuristicPilot()" if self.batched else "HeuristicPilot(batched=False)"


class LanderOutcome(gym.Wrapper):
    """Adds the episode's outcome to ``info`` from the env's own state: ``is_success`` (landed, at rest),
    ``crashed`` (body contact or off screen) and ``outcome`` (``landed``, ``crashed`` or ``running``)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        lander = self.env.unwrapped
        # Gymnasium's order: a body at rest ends the episode with +100 even where the crash test also holds
        landed = bool(terminated and not lander.lander.awake)
        crashed = bool(terminated and not landed and (lander.game_over or abs(float(obs[0])) >= 1.0))
        info = {**info, "is_success": landed, "crashed": crashed, "outcome": "landed" if landed else "crashed" if crashed else "running"}
        return obs, reward, terminated, truncated, info


def _check(options: Mapping[str, Any]) -> None:
    if not isinstance(options["enable_wind"], bool):
        raise ValueError(f"option 'enable_wind' must be true or false, got {options['enable_wind']!r}")
    for name, (low, high) in RANGES.items():
        value = options[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
            raise ValueError(f"option {name!r} must be a number in [{low:g}, {high:g}] (Gymnasium's documented range), got {value!r}")
    g = options["gravity"]
    if isinstance(g, bool) or not isinstance(g, (int, float)) or not GRAVITY_RANGE[0] < g < GRAVITY_RANGE[1]:
        raise ValueError(f"option 'gravity' must be a number in ({GRAVITY_RANGE[0]:g}, {GRAVITY_RANGE[1]:g}), got {g!r}")


def make_env(options: Mapping[str, Any], render_mode: Optional[str] = None) -> gym.Env:
    """The lander with the task's options, its outcomes in ``info`` and a replayable reset (``render_mode="rgb_array"``
    for frames)."""
    env = gym.make(
        ENV_ID,
        render_mode=render_mode,
        enable_wind=bool(options["enable_wind"]),
        wind_power=float(options["wind_power"]),
        turbulence_power=float(options["turbulence_power"]),
        gravity=float(options["gravity"]),
    )
    return SeededReset(LanderOutcome(env))


TASK = Task(
    name="lunar_lander",
    description="Gymnasium's LunarLanderContinuous-v3 in wind, flown by Gymnasium's heuristic pilot",
    defaults=OPTIONS,
    make_env=make_env,
    make_baseline=lambda options: HeuristicPilot(),
    check=_check,
    success="is_success",
    failure="crashed",
    metrics={
        "return_mean": "mean test return",
        "goal_rate": "landing rate: terminated at rest (the +100 terminal reward)",
        "collision_rate": "crash rate: terminated by body contact or leaving the screen (the -100 terminal reward)",
    },
)
