"""The do-no-harm gates of the Q switch: options that narrow where the agent may act or what it may propose.

Issue 39's candidates (decision 0031 (docs/decisions/0031-do-no-harm-by-design.md)): each keeps the switch's comparison and adds a
condition, and none did both no harm and gain on the lander. They stay options, off by default:

- ``q_calibrated=k``: the margin is at least ``k`` times the critic's error measured on what actually ran
  (:class:`~shadowrl.shadow.calibration.CriticCalibration`), so ties the critic cannot resolve go to π^b.
- ``q_floor=v``: the agent may act only where the critic is sure that π^b is headed below ``v`` (in return units):
  ``Q(s, a^b) + 2 * error < v``. Where π^b is doing well the switch never hands over, whatever the critics think of the
  agent's proposal. ``q_floor_error="episode"`` measures the error of the critic's mean over an episode instead.
- ``residual=alpha`` (DDPG, TD3): the agent proposes ``clip(a^b(s) + alpha * mu(s))``, a bounded change of π^b's action
  that starts at zero (:class:`BaselineResidualActor`), so its proposals start where the critic has data.
- ``q_bc=alpha`` (DDPG, TD3): TD3+BC's actor loss towards π^b's action (:func:`actor_objective`).

The twin-critic reductions ``"agree"`` and ``"lcb"`` are part of the rule itself (:class:`~shadowrl.shadow.q_switch.QSwitchRule`).
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import torch as th
from stable_baselines3 import SAC
from torch.nn import functional as F

from shadowrl.shadow.calibration import ERROR_MEASURES, CriticCalibration
from shadowrl.shadow.choices import check_choice

FLOOR_ERRORS = 2.0
"""``q_floor``'s gate opens where ``Q(s, a^b)`` lies this many measured errors below the floor (the 2 of every paired reading here)."""


def _positive_or_none(name: str, value: Any, positive: bool = True) -> Optional[float]:
    ok = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value) and (value > 0 or not positive))
    if not ok:
        raise ValueError(f"{name} must be None or a finite number{' > 0' if positive else ' (in return units)'}, got {value!r}")
    return None if value is None else float(value)


class HarmGatesMixin:
    """The gates' settings, their checks and their state; mixed into :class:`~shadowrl.shadow.q_switch.QSwitchMixin`."""

    q_rule: Any
    residual: Optional[float]
    q_bc: Optional[float]
    q_calibrated: Optional[float]
    q_floor: Optional[float]
    calibration: Optional[CriticCalibration]

    def _init_harm_gates(self, residual: Any, q_bc: Any, q_calibrated: Any, q_floor: Any, q_floor_error: str) -> None:
        self.residual = _positive_or_none("residual", residual)
        self.q_bc = _positive_or_none("q_bc", q_bc)
        if self.q_bc is not None and isinstance(self, SAC):
            raise ValueError("q_bc is TD3+BC's actor loss, for ShadowDDPG and ShadowTD3; ShadowSAC trains SAC's own actor and would ignore it")
        self.q_calibrated = _positive_or_none("q_calibrated", q_calibrated)
        self.q_floor = _positive_or_none("q_floor", q_floor, positive=False)
        self.q_floor_error = check_choice("q_floor_error", q_floor_error, ERROR_MEASURES)
        if self.q_floor_error != "step" and self.q_floor is None:
            raise ValueError(f"q_floor_error={q_floor_error!r} needs a q_floor, got q_floor=None")
        self.calibration = None

    def _init_calibration(self) -> None:
        """After SB3's set-up (it needs ``learning_starts`` and ``gamma``): the critic's calibration, where a gate reads it."""
        if self.q_calibrated is not None or self.q_floor is not None:
            window = max(1_000, int(self.learning_starts))  # type: ignore[attr-defined]
            self.calibration = CriticCalibration(self.gamma, window, per=self.q_floor_error)  # type: ignore[attr-defined]

    def _setup_residual(self) -> None:
        """``residual``: the actor and its target become :class:`BaselineResidualActor` (SB3's set-up and load alike)."""
        if getattr(self, "residual", None) is None:
            return
        policy = self.policy  # type: ignore[attr-defined]
        if not hasattr(policy, "actor_target"):
            raise ValueError(f"residual needs a DDPG or TD3 actor (with a target), got {type(self).__name__}")
        for name in ("actor", "actor_target"):
            zero_last_layer(getattr(policy, name))
            setattr(policy, name, BaselineResidualActor(getattr(policy, name), self._baseline_scaled_tensor, self.residual))  # type: ignore[attr-defined]
        self._create_aliases()  # type: ignore[attr-defined]

    def margin(self) -> float:
        """What the agent must beat π^b by: the rule's ``q_margin``, or with ``q_calibrated=k`` at least ``k`` times the
        critic's error on what actually ran (:class:`~shadowrl.shadow.calibration.CriticCalibration`)."""
        if self.q_calibrated is None or self.calibration is None:
            return self.q_rule.margin
        return max(self.q_rule.margin, self.q_calibrated * self.calibration.value)

    def floor_open(self, q_baseline: Any) -> Any:
        """Where ``q_floor`` lets the agent act at all: only where the critic is sure that π^b's continuation ends below
        the floor, ``Q(s, a^b) + 2 * error < q_floor`` (the error as :meth:`margin` measures it; infinite before the
        first check, so the gate starts closed). Rows of numpy arrays or tensors alike."""
        assert self.q_floor is not None and self.calibration is not None, "no q_floor set"
        return q_baseline + FLOOR_ERRORS * self.calibration.value < self.q_floor

    def _record_calibration(self, obs: np.ndarray, buffer_action: np.ndarray, reward: np.ndarray, dones: np.ndarray, infos: list) -> None:
        """Each transition that ran, for the critic's calibration (where a gate reads it)."""
        if self.calibration is None:
            return
        for i, info in enumerate(infos):
            truncated = bool(info.get("TimeLimit.truncated", False))
            self.calibration.record(obs[i], buffer_action[i], float(reward[i]), bool(dones[i]) and not truncated, truncated)

    def _recheck_calibration(self) -> None:
        """After each update: the calibration re-checked with the updated critic."""
        if self.calibration is not None:
            error = self.calibration.update(lambda obs, actions: self.q_values(obs, actions, side="baseline"))  # type: ignore[attr-defined]
            self.logger.record("train/critic_calibration_error", error)  # type: ignore[attr-defined]


def actor_objective(algo: Any, obs: th.Tensor) -> th.Tensor:
    """The actor's loss: SB3's ``-Q1(s, mu(s))``; with ``q_bc=alpha``, TD3+BC's (Fujimoto & Gu 2021) towards the
    *baseline's* action, ``-alpha / mean|Q1| * Q1(s, mu(s)) + (mu(s) - a^b(s))^2``, so the agent's proposals leave
    π^b's only as far as the critic's gain outweighs the distance."""
    action = algo.actor(obs)
    q = algo.critic.q1_forward(obs, action)
    if algo.q_bc is None:
        return -q.mean()
    weight = algo.q_bc / q.abs().mean().detach()
    return -weight * q.mean() + F.mse_loss(action, algo._baseline_scaled_tensor(obs))


class BaselineResidualActor(th.nn.Module):
    """The agent's proposal as a bounded change of the baseline's: ``clip(a^b(s) + scale * mu(s), -1, 1)`` on scaled
    actions, with ``mu`` a DDPG/TD3 actor whose last layer starts at zero (so the first proposal is ``a^b``).

    It stands where SB3 puts the actor (``policy.actor`` and ``policy.actor_target``), so SB3's own ``train()``
    learns ``mu`` through the critic of the *executed* action, and ``predict`` gives the proposal.
    """

    def __init__(self, actor: th.nn.Module, baseline_scaled: Any, scale: float) -> None:
        super().__init__()
        self.actor = actor
        self.optimizer = getattr(actor, "optimizer", None)
        self._baseline_scaled = baseline_scaled
        self.scale = float(scale)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return (self._baseline_scaled(obs) + self.scale * self.actor(obs)).clamp(-1.0, 1.0)

    def set_training_mode(self, mode: bool) -> None:
        self.actor.set_training_mode(mode)
        self.train(mode)


def zero_last_layer(actor: th.nn.Module) -> None:
    """Zero the last linear layer of a DDPG/TD3 actor's ``mu``: its output starts at 0, its gradient does not."""
    last = [m for m in actor.mu.modules() if isinstance(m, th.nn.Linear)][-1]  # type: ignore[union-attr]
    with th.no_grad():
        last.weight.zero_()
        last.bias.zero_()
