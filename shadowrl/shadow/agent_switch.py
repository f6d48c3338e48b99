"""Control authority by agent (paper Sec. 4.1.1): the agent learns an extra action that picks who acts.

A plain Gymnasium wrapper, so it works with any SB3 algorithm (DDPG, TD3, SAC, PPO) unchanged.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from shadowrl.controllers import ControllerLike, act
from shadowrl.shadow.choices import check_choice


def check_eta(eta: float) -> float:
    if not (isinstance(eta, (int, float, np.floating)) and 0.0 <= float(eta) <= 1.0):
        raise ValueError(f"eta must lie in [0, 1], got {eta!r}")
    return float(eta)


def check_lam(lam: float) -> float:
    if not (isinstance(lam, (int, float, np.floating)) and np.isfinite(lam) and float(lam) >= 0.0):
        raise ValueError(f"lam (regularisation strength lambda) must be a finite number >= 0, got {lam!r}")
    return float(lam)


DECISION_RULES = ("threshold", "bernoulli")
"""How the agent switch picks who acts in training: ``a_decision > eta``, or a coin with P(agent) = ``a_decision``."""
DECISION_MAPS = ("linear", "clip")
"""Raw decision output in [-1, 1] to ``a_decision``: ``(raw + 1) / 2`` or ``clip(raw, 0, 1)`` (the paper's "truncation")."""
DECISION_GRADIENTS = ("plain", "inverting", "inverting_linear")
"""The decision entry's final layer (DDPG/TD3): tanh; tanh with inverted gradients after it
(``shadowrl.networks.InvertingTanh``); or no tanh, bounded by inverted gradients (``InvertingLinear``, the paper's form)."""


def decision_probability(raw: np.ndarray, mapping: str = "linear") -> np.ndarray:
    """Map the raw decision action in [-1, 1] to the paper's ``a_decision`` in [0, 1].

    ``linear`` uses the whole output range; ``clip`` reads Sec. 5.1's "truncation of a_decision"
    literally, so every raw value <= 0 means "baseline" and the baseline side is a flat plateau.
    """
    raw = np.clip(raw, -1.0, 1.0)
    if check_choice("decision_map", mapping, DECISION_MAPS) == "linear":
        return (raw + 1.0) / 2.0
    return np.clip(raw, 0.0, 1.0)


def agent_acts(a_decision: np.ndarray, eta: float) -> np.ndarray:
    """The switch (paper Sec. 4.1.1): the agent's action runs where ``a_decision > eta``; training and deployment alike."""
    return np.asarray(a_decision) > eta


def regularisation_reward(agent_action: np.ndarray, baseline_action: np.ndarray, lam: float) -> float:
    """The penalty added to every step's reward, whoever acted (paper Eq. 5): ``r_reg = -lam * ||a^a - a^b||_2``."""
    return -lam * float(np.linalg.norm(agent_action - baseline_action))


class AgentDecisionWrapper(gym.Wrapper):
    """Add one action dimension, ``a_decision``, that hands control to the agent or the baseline.

    The wrapped action space is the env's Box plus one entry in ``[-1, 1]``, mapped linearly to
    ``a_decision in [0, 1]``. The agent's action ``a^a`` runs if ``a_decision > eta``, otherwise the
    baseline's ``a^b``. The reward gains ``r_reg = -lam * ||a^a - a^b||_2`` on every step, whoever
    acted (paper Eq. 5), which pulls the agent towards the baseline.

    ``info`` gains ``agent_acted`` (bool), ``agent_action``, ``baseline_action``,
    ``executed_action``, ``a_decision``, ``reward_reg`` and ``env_reward`` (the reward before the penalty).

    With ``rule="bernoulli"`` (the paper calls ``a_decision`` "the probability of executing the
    agent action") a^a runs with probability ``a_decision`` during training, so the expected return
    is linear in ``a_decision`` instead of a step at ``eta``. The coin comes from the wrapper's own
    generator, seeded from ``reset(seed=...)``, so the env's scenario stream is the same under either
    rule. Deployment (:class:`shadowrl.CombinedPolicy`) always thresholds at ``eta``.

    :param env: environment with a Box action space
    :param controller: batched baseline ``obs -> action``
    :param eta: threshold on ``a_decision``, in [0, 1]
    :param lam: regularisation strength ``lambda >= 0``
    :param rule: ``"threshold"`` or ``"bernoulli"`` (see above)
    :param mapping: ``"linear"`` or ``"clip"``, see :func:`decision_probability`
    """

    def __init__(
        self,
        env: gym.Env,
        controller: ControllerLike,
        eta: float = 0.5,
        lam: float = 0.0,
        rule: str = "threshold",
        mapping: str = "linear",
    ) -> None:
        super().__init__(env)
        self.rule = check_choice("decision_rule", rule, DECISION_RULES)
        self.mapping = check_choice("decision_map", mapping, DECISION_MAPS)
        self._coin = np.random.default_rng()
        if not isinstance(env.action_space, spaces.Box) or len(env.action_space.shape) != 1:
            raise ValueError(f"AgentDecisionWrapper needs a 1-D Box action space, got {env.action_space}")
        self.controller = controller
        self.eta = check_eta(eta)
        self.lam = check_lam(lam)
        inner = env.action_space
        self.action_space = spaces.Box(
            low=np.append(inner.low, -1.0).astype(inner.dtype),
            high=np.append(inner.high, 1.0).astype(inner.dtype),
            dtype=inner.dtype,
        )
        self._inner_low, self._inner_high = inner.low.astype(np.float64), inner.high.astype(np.float64)
        self._last_obs: Optional[np.ndarray] = None

    def split(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Split (batched) augmented actions into the agent's action and ``a_decision`` in [0, 1]."""
        action = np.asarray(action, dtype=np.float64)
        return action[..., :-1], decision_probability(action[..., -1], self.mapping)

    def baseline_action(self, obs: np.ndarray) -> np.ndarray:
        return np.clip(act(self.controller, obs), self._inner_low, self._inner_high)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._coin = np.random.default_rng([int(seed), 0x5EED])
        self._last_obs = obs
        return obs, info

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action.tolist()}")
        if self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        agent_action, a_decision = self.split(action)
        agent_action = np.clip(agent_action, self._inner_low, self._inner_high)
        baseline_action = self.baseline_action(self._last_obs)
        # the switch: a threshold on a_decision, or (rule="bernoulli", training only) a coin with P(agent) = a_decision
        agent_acted = bool(self._coin.random() < a_decision) if self.rule == "bernoulli" else bool(agent_acts(a_decision, self.eta))
        executed = agent_action if agent_acted else baseline_action
        obs, reward, terminated, truncated, info = self.env.step(executed.astype(self.env.action_space.dtype))
        reward_reg = regularisation_reward(agent_action, baseline_action, self.lam)
        self._last_obs = obs
        info = dict(info)
        info.update(
            agent_acted=agent_acted,
            agent_action=agent_action,
            baseline_action=baseline_action,
            executed_action=executed,
            a_decision=float(a_decision),
            reward_reg=reward_reg,
            env_reward=float(reward),
        )
        return obs, float(reward) + reward_reg, terminated, truncated, info


BASELINE_DECISION = -1.0
"""The raw decision output that means "the baseline acts" under either mapping (a_decision = 0)."""


def labelled_baseline_learner(base: type) -> type:
    """An SB3 off-policy class that also learns from the baseline prefix, labelled as the baseline's decision.

    Jump-start implementations send the guide's actions through the replay buffer; for control authority
    by agent this stores every prefix transition as ``(a^b, a_decision = 0)``. The training env must be
    ``AgentDecisionWrapper(BaselinePrefix(..., record=True))``. The regularisation penalty of such a
    transition is 0 (its a^a is a^b), so its reward is the system's own.
    """
    from shadowrl.shadow.prefix import store_prefix_transitions

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos):  # type: ignore[no-untyped-def]
        base._store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos)
        store_prefix_transitions(self, replay_buffer, dones, decision=BASELINE_DECISION)

    return type(f"Labelled{base.__name__}", (base,), {"_store_transition": _store_transition, "__doc__": labelled_baseline_learner.__doc__})
