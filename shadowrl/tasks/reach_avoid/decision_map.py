"""The decision map of a trained Q-switch model (paper Fig. 5) over all agent positions.

The paper plots ``Q(s,a^a) / Q(s,a^b)`` and reads "agent acts where > 1". That reading holds only
where ``Q(s,a^b) > 0``: with a reward of -1 per step, Q is negative where the goal is far, and
there the ratio is > 1 exactly when the agent's action looks *worse*. The difference
``Q(s,a^a) - Q(s,a^b)`` (against the margin) is what the switch actually compares.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from shadowrl.controllers import ControllerLike, act
from shadowrl.shadow.combined import CombinedPolicy
from shadowrl.tasks.reach_avoid.env import SIZE, ReachAvoidEnv

SAME_ACTION_TOL = 1e-3
"""Positions where the agent's and the baseline's actions differ by at most this (max norm, actions in
[-1, 1]) run the same action whoever acts, and are counted as neither. There ``Q(s,a^a)`` and
``Q(s,a^b)`` differ only by float32 rounding (|ΔQ| <= 0.015 on the shipped Q-switch models, where
the colour scale of ΔQ spans about ±15), so the switch's choice is noise: one `make figures` whose
matmuls rounded differently moved about 100 of seed 0's 6,561 positions (decision 0016
(docs/decisions/0016-decision-map-same-action.md))."""


@dataclass
class DecisionGrid:
    xs: np.ndarray
    ys: np.ndarray
    q_agent: np.ndarray  # (ny, nx)
    q_baseline: np.ndarray
    agent_acts: np.ndarray
    baseline_blocked: np.ndarray
    scenario: dict[str, Any]
    margin: float
    same_action: np.ndarray
    """Where both actions agree within :data:`SAME_ACTION_TOL`: who acts changes nothing there."""

    @property
    def ratio(self) -> np.ndarray:
        return self.q_agent / self.q_baseline

    @property
    def difference(self) -> np.ndarray:
        return self.q_agent - self.q_baseline

    def stats(self) -> dict[str, float]:
        """Agent share of positions where the baseline is blocked vs where it reaches the goal, over the
        positions where the two actions differ (elsewhere who acts changes nothing, and is rounding noise)."""
        differ = ~self.same_action
        blocked, free = self.baseline_blocked & differ, ~self.baseline_blocked & differ
        return {
            "agent_share_blocked": float(self.agent_acts[blocked].mean()) if blocked.any() else float("nan"),
            "agent_share_free": float(self.agent_acts[free].mean()) if free.any() else float("nan"),
            "blocked_fraction": float(self.baseline_blocked.mean()),
            "same_action_fraction": float(self.same_action.mean()),
            "same_action_max_abs_dq": float(np.abs(self.difference[self.same_action]).max()) if self.same_action.any() else float("nan"),
            "ratio_reading_agrees": float(((self.ratio > 1) == self.agent_acts)[differ].mean()) if differ.any() else float("nan"),
            "q_baseline_negative": float((self.q_baseline < 0).mean()),
        }


def _env(epsilon: float) -> ReachAvoidEnv:
    return ReachAvoidEnv(epsilon=epsilon)


def scenario_observations(scenario: dict[str, Any], xs: np.ndarray, ys: np.ndarray, epsilon: float = 0.02) -> np.ndarray:
    """The env's observation at every grid position, with the scenario's goal and obstacle: each one is what
    ``reset(options=...)`` returns with the agent placed there, so the layout is the env's own."""
    env = _env(epsilon)
    X, Y = np.meshgrid(xs, ys)
    fixed = {"goal": scenario["goal"], "obstacle": scenario.get("obstacle")}
    return np.stack([env.reset(options={**fixed, "agent": (float(x), float(y))})[0] for x, y in zip(X.ravel(), Y.ravel())])


def baseline_blocked(scenario: dict[str, Any], starts: np.ndarray, controller: ControllerLike, epsilon: float, steps: int = 30) -> np.ndarray:
    """True where the baseline, started at each of ``starts`` (rows ``(x, y)``) in the scenario, does not reach the goal.

    Each start is an episode of the env itself (its dynamics, its collision rule). A deterministic controller
    that did not move in one step never moves again, so such an episode stops there; ``steps`` bounds the rest.
    """
    env = _env(epsilon)
    fixed = {"goal": scenario["goal"], "obstacle": scenario.get("obstacle")}
    blocked = np.ones(len(starts), dtype=bool)
    for i, (x, y) in enumerate(np.asarray(starts, dtype=np.float64)):
        obs, info = env.reset(options={**fixed, "agent": (float(x), float(y))})
        if info["is_goal_reached"]:
            blocked[i] = False
            continue
        for _ in range(steps):
            before = obs[:2].copy()
            obs, _, terminated, _, info = env.step(np.clip(act(controller, obs), -1.0, 1.0).astype(np.float32))
            if terminated:
                blocked[i] = False
                break
            if np.array_equal(obs[:2], before):
                break
    return blocked


def decision_grid(policy: CombinedPolicy, scenario: dict[str, Any], epsilon: float, n: int = 81) -> DecisionGrid:
    """Evaluate the Q switch at every position of an ``n x n`` grid over the square."""
    if policy.switch != "q":
        raise ValueError("the decision heatmap needs a Q-switch model")
    if n < 2:
        raise ValueError(f"grid size n must be >= 2, got {n}")
    xs = ys = np.linspace(0.0, SIZE, n)
    obs = scenario_observations(scenario, xs, ys, epsilon)
    d = policy.decision(obs)
    shape = (n, n)
    return DecisionGrid(
        xs=xs,
        ys=ys,
        q_agent=d["q_agent"].reshape(shape),
        q_baseline=d["q_baseline"].reshape(shape),
        agent_acts=np.asarray(d["agent_acted"]).reshape(shape),
        baseline_blocked=baseline_blocked(scenario, obs[:, :2], policy.baseline, epsilon).reshape(shape),
        scenario=scenario,
        margin=float(policy.model.q_rule.margin),
        same_action=(np.abs(np.asarray(d["agent_action"]) - np.asarray(d["baseline_action"])).max(axis=1) <= SAME_ACTION_TOL).reshape(shape),
    )
