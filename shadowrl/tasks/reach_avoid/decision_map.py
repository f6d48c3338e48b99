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

SIZE = 10.0

SAME_ACTION_TOL = 1e-3
"""Positions where the agent's and the baseline's actions differ by at most this (max norm, actions in
[-1, 1]) run the same action whoever acts, and are counted as neither. There ``Q(s,a^a)`` and
``Q(s,a^b)`` differ only by float32 rounding (|ΔQ| <= 0.015 on the shipped Q-switch models, where
the colour scale of ΔQ spans about ±15), so the switch's choice is noise: one `make figures` whose
matmuls rounded differently moved about 100 of seed 0's 6,561 positions (docs/decisions.md,
"Decision map: positions with the same action")."""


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


def scenario_observations(scenario: dict[str, Any], xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Reach-avoid observations for every grid position with the scenario's goal and obstacle."""
    X, Y = np.meshgrid(xs, ys)
    obs = np.zeros((X.size, 9), dtype=np.float32)
    obs[:, 0], obs[:, 1] = X.ravel(), Y.ravel()
    obs[:, 2:4] = scenario["goal"]
    if scenario.get("obstacle") is not None:
        obs[:, 4:8] = np.asarray(scenario["obstacle"], dtype=np.float32).reshape(-1)
        obs[:, 8] = 1.0
    return obs


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _hits(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Vectorised closed-segment intersection of rows p1-p2 with the segment q1-q2 (touching counts)."""
    d1, d2 = _cross(p1, p2, np.broadcast_to(q1, p1.shape)), _cross(p1, p2, np.broadcast_to(q2, p1.shape))
    d3, d4 = _cross(np.broadcast_to(q1, p1.shape), np.broadcast_to(q2, p1.shape), p1), _cross(np.broadcast_to(q1, p1.shape), np.broadcast_to(q2, p1.shape), p2)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)

    def on(a, b, c):  # c on segment a-b given collinear
        return (np.minimum(a[..., 0], b[..., 0]) <= c[..., 0]) & (c[..., 0] <= np.maximum(a[..., 0], b[..., 0])) & (
            np.minimum(a[..., 1], b[..., 1]) <= c[..., 1]) & (c[..., 1] <= np.maximum(a[..., 1], b[..., 1]))

    Q1, Q2 = np.broadcast_to(q1, p1.shape), np.broadcast_to(q2, p1.shape)
    touch = ((d1 == 0) & on(p1, p2, Q1)) | ((d2 == 0) & on(p1, p2, Q2)) | ((d3 == 0) & on(Q1, Q2, p1)) | ((d4 == 0) & on(Q1, Q2, p2))
    return proper | touch


def baseline_blocked(obs: np.ndarray, controller: ControllerLike, epsilon: float, steps: int = 30) -> np.ndarray:
    """True where the baseline, started at each observation's position, does not reach the goal.

    Simulates the reach-avoid dynamics vectorised (the go-to-goal baseline needs at most 10 free
    steps; a stuck one never moves again), so 30 steps decide every position.
    """
    pos = obs[:, 0:2].astype(np.float64).copy()
    goal = obs[:, 2:4].astype(np.float64)
    has = obs[:, 8] > 0.5
    q1, q2 = obs[:, 4:6].astype(np.float64), obs[:, 6:8].astype(np.float64)
    reached = np.linalg.norm(pos - goal, axis=1) <= epsilon
    for _ in range(steps):
        cur = obs.copy()
        cur[:, 0:2] = pos
        new = np.clip(pos + np.clip(act(controller, cur), -1, 1), 0.0, SIZE)
        blocked_move = has & _hits(pos, new, q1, q2)
        pos = np.where((blocked_move | reached)[:, None], pos, new)
        reached |= np.linalg.norm(pos - goal, axis=1) <= epsilon
    return ~reached


def decision_grid(policy: CombinedPolicy, scenario: dict[str, Any], epsilon: float, n: int = 81) -> DecisionGrid:
    """Evaluate the Q switch at every position of an ``n x n`` grid over the square."""
    if policy.switch != "q":
        raise ValueError("the decision heatmap needs a Q-switch model")
    if n < 2:
        raise ValueError(f"grid size n must be >= 2, got {n}")
    xs = ys = np.linspace(0.0, SIZE, n)
    obs = scenario_observations(scenario, xs, ys)
    d = policy.decision(obs)
    shape = (n, n)
    return DecisionGrid(
        xs=xs, ys=ys, q_agent=d["q_agent"].reshape(shape), q_baseline=d["q_baseline"].reshape(shape),
        agent_acts=np.asarray(d["agent_acted"]).reshape(shape),
        baseline_blocked=baseline_blocked(obs, policy.baseline, epsilon).reshape(shape),
        scenario=scenario, margin=float(policy.model.q_rule.margin),
        same_action=(np.abs(np.asarray(d["agent_action"]) - np.asarray(d["baseline_action"])).max(axis=1) <= SAME_ACTION_TOL).reshape(shape),
    )
