"""The combined policy pi^c as one object, for deployment and evaluation.

``predict(obs) -> (action, agent_acted)``, batched like SB3's ``predict``. It knows no specific
env: it needs the trained SB3 model and the baseline controller. ``agent_policy`` and
``baseline_policy`` give pi^a and pi^b with the same interface, so evaluation treats all three alike.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np

from shadowrl.controllers import ControllerLike, act
from shadowrl.shadow.agent_switch import (
    DECISION_MAPS,
    agent_acts,
    check_choice,
    check_eta,
    decision_probability,
)

PolicyFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def is_q_switch(model: Any) -> bool:
    """A Q-switch learner (``ShadowDDPG``, ``ShadowTD3``, ``ShadowSAC``): it carries the rule and decides itself. Read off
    the model, not its class, so this module needs nothing of ``q_switch`` (which builds on it)."""
    return hasattr(model, "q_rule") and callable(getattr(model, "decide", None))


class CombinedPolicy:
    """pi^c: runs the agent's action where the switch says so and the baseline's elsewhere.

    :param model: a trained SB3 model; a :class:`QSwitchMixin` model (``switch="q"``), or any
        model trained on an :class:`AgentDecisionWrapper` env (``switch="agent"``)
    :param baseline: batched baseline controller; defaults to ``model.baseline`` for the Q switch
    :param switch: ``"q"`` or ``"agent"``; inferred from the model if left out
    :param eta: threshold for ``switch="agent"``; default: the model's own (an :class:`AgentDecisionDDPG`/``TD3``
        keeps the wrapper's), else 0.5. Raising it at deployment trades agent share for the baseline's steps.
    :param decision_map: ``switch="agent"``: how the raw decision output maps to ``a_decision``
        (the wrapper's ``mapping``; see :func:`shadowrl.shadow.agent_switch.decision_probability`); default: the model's own, else ``"linear"``
    :param deterministic: use the deterministic agent action (evaluation) or the exploring one
    """

    def __init__(
        self,
        model: Any,
        baseline: Optional[ControllerLike] = None,
        switch: Optional[str] = None,
        eta: Optional[float] = None,
        deterministic: bool = True,
        decision_map: Optional[str] = None,
    ) -> None:
        if switch is None:
            switch = "q" if is_q_switch(model) else "agent"
        if switch not in ("q", "agent"):
            raise ValueError(f"switch must be 'q' or 'agent', got {switch!r}")
        if switch == "q" and not is_q_switch(model):
            raise ValueError("switch='q' needs a Q-switch model (ShadowDDPG, ShadowTD3 or ShadowSAC)")
        if baseline is None:
            baseline = getattr(model, "baseline", None)
        if baseline is None:
            raise ValueError("baseline controller is required")
        self.model = model
        self.baseline = baseline
        self.switch = switch
        self.eta = check_eta(eta if eta is not None else getattr(model, "eta", 0.5))
        self.decision_map = check_choice("decision_map", decision_map or getattr(model, "decision_map", "linear"), DECISION_MAPS)
        self.deterministic = deterministic
        space = model.action_space
        n = space.shape[0] - (1 if switch == "agent" else 0)
        self._low, self._high = space.low[:n].astype(np.float64), space.high[:n].astype(np.float64)

    def _baseline(self, obs: np.ndarray) -> np.ndarray:
        return np.clip(act(self.baseline, obs), self._low, self._high)

    def _agent_predict(self, obs: np.ndarray) -> tuple[np.ndarray, Any]:
        """The learner's own output: ``predict_agent`` where the learner's ``predict`` is π^c (the package's learners)."""
        return getattr(self.model, "predict_agent", self.model.predict)(obs, deterministic=self.deterministic)

    def agent_action(self, obs: np.ndarray) -> np.ndarray:
        """pi^a(obs): the agent's own action (without the decision entry for ``switch="agent"``)."""
        action, _ = self._agent_predict(obs)
        action = np.asarray(action, dtype=np.float64)
        return action[..., :-1] if self.switch == "agent" else action

    def decision(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """Everything the switch computes for (batched) ``obs``: both actions and who acts.

        For the Q switch also ``q_agent`` and ``q_baseline``; for the agent switch ``a_decision``.
        """
        obs = np.asarray(obs, dtype=np.float32)
        batched = obs if obs.ndim > 1 else obs[None]
        raw, _ = self._agent_predict(batched)
        raw = np.asarray(raw, dtype=np.float64)
        baseline = self._baseline(batched)
        out: dict[str, np.ndarray] = {"baseline_action": baseline}
        if self.switch == "agent":
            agent = np.clip(raw[:, :-1], self._low, self._high)
            a_dec = decision_probability(raw[:, -1], self.decision_map)
            out.update(agent_action=agent, a_decision=a_dec, agent_acted=agent_acts(a_dec, self.eta))
        else:
            agent = raw
            norm_obs = self.model._vec_normalize_env.normalize_obs(batched) if self.model._vec_normalize_env is not None else batched
            scale = self.model.policy.scale_action
            acted, q_a, q_b = self.model.decide(norm_obs, scale(agent), scale(baseline))
            out.update(agent_action=agent, q_agent=q_a, q_baseline=q_b, agent_acted=acted)
        if obs.ndim == 1:
            out = {k: v[0] for k, v in out.items()}
        return out

    def predict(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(action, agent_acted)`` for one observation or a batch."""
        d = self.decision(obs)
        acted = np.asarray(d["agent_acted"])
        action = np.where(acted[..., None], d["agent_action"], d["baseline_action"])
        return action, acted

    __call__ = predict

    # pi^a and pi^b with the same interface -----------------------------------------
    def agent_policy(self) -> PolicyFn:
        def policy(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            action = np.clip(self.agent_action(obs), self._low, self._high)
            return action, np.ones(action.shape[:-1], dtype=bool)

        return policy

    def baseline_policy(self) -> PolicyFn:
        return baseline_policy(self.baseline, self._low, self._high)


def baseline_policy(baseline: ControllerLike, low: np.ndarray, high: np.ndarray) -> PolicyFn:
    """pi^b with the ``(action, agent_acted)`` interface (``agent_acted`` is always False)."""

    def policy(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        action = np.clip(act(baseline, obs), low, high)
        return action, np.zeros(action.shape[:-1], dtype=bool)

    return policy


def agent_only_policy(model: Any) -> PolicyFn:
    """pi^a for a model trained without shadow mode."""
    low, high = model.action_space.low.astype(np.float64), model.action_space.high.astype(np.float64)

    def policy(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        action, _ = model.predict(obs, deterministic=True)
        action = np.clip(np.asarray(action, dtype=np.float64), low, high)
        return action, np.ones(action.shape[:-1], dtype=bool)

    return policy
