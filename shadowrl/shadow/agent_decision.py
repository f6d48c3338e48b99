"""Control authority by agent, as a learner: DDPG and TD3 whose decision output is bounded by inverted gradients.

The agent switch itself is an env wrapper (:class:`~shadowrl.shadow.agent_switch.AgentDecisionWrapper`), so
any SB3 algorithm can train on it. With plain DDPG the decision entry ends in ``tanh``; the critic pushes it
to a bound, tanh saturates, its gradient vanishes and the decision freezes (21 of the 30 shipped reach-avoid
runs; decision 0011 (docs/decisions/0011-why-the-decision-freezes.md)). These classes build the actor with the decision entry
linear and bounded by Hausknecht & Stone's inverted gradients instead (:class:`shadowrl.networks.InvertingLinear`),
as a policy class, so ``save``/``load`` keep the layer and training resumes with it.

``preset="default"`` is the form confirmed here to learn; ``preset="paper"`` is the paper's literal reading
(a tanh decision, DDPG's single critic). An explicit argument always wins over the preset.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import torch as th
from stable_baselines3 import DDPG, TD3
from stable_baselines3.common.env_util import unwrap_wrapper
from stable_baselines3.td3.policies import Actor, TD3Policy

from shadowrl.controllers import ControllerLike, act
from shadowrl.networks import FINAL_LAYERS, InvertingLinear
from shadowrl.shadow.agent_switch import (
    BASELINE_DECISION,
    DECISION_GRADIENTS,
    AgentDecisionWrapper,
    check_choice,
)
from shadowrl.shadow.choices import WARMUPS
from shadowrl.shadow.earned import EarnedControlMixin, check_same_controller, library_sb3_kwargs

DECISION_INITS = ("random", "baseline")
"""How the actor's decision entry starts: ``random``, SB3's initialisation (the untrained decision hands some states to the
untrained agent); ``baseline``, the untrained decision is "the baseline acts" everywhere (:func:`start_on_baseline`)."""

PRESETS = ("default", "paper")
"""Named settings of the shadow-mode learners: the package's confirmed default, and the paper's literal reading."""

AGENT_DECISION_PRESETS: dict[str, dict[str, Any]] = {
    "default": {"decision_gradient": "inverting_linear", "n_critics": 2, "gate": "episode"},
    "paper": {"decision_gradient": "plain", "n_critics": 1, "gate": None},
}
"""Per preset, the decision entry's final layer, the critics (TD3 always keeps its two) and the episode gate
(:mod:`shadowrl.shadow.earned`; ``None``: the paper's behaviour, no gate)."""


def check_preset(preset: str) -> str:
    return check_choice("preset", preset, PRESETS)


class AgentDecisionPolicy(TD3Policy):
    """SB3's ``TD3Policy`` (also DDPG's) with the last action entry, the decision, given its own final layer.

    :param decision_gradient: ``"inverting_linear"`` (no tanh, bounded by inverted gradients),
        ``"inverting"`` (tanh, inverted gradients after it) or ``"plain"`` (tanh, SB3's actor unchanged)
    """

    def __init__(self, *args: Any, decision_gradient: str = "inverting_linear", **kwargs: Any) -> None:
        self.decision_gradient = check_choice("decision_gradient", decision_gradient, DECISION_GRADIENTS)
        super().__init__(*args, **kwargs)

    def make_actor(self, features_extractor: Any = None) -> Actor:
        actor = super().make_actor(features_extractor)
        if self.decision_gradient != "plain":
            if not isinstance(actor.mu[-1], th.nn.Tanh):
                raise ValueError(f"decision_gradient={self.decision_gradient!r} needs an actor ending in Tanh, got {actor.mu[-1]!r}")
            actor.mu[-1] = FINAL_LAYERS[self.decision_gradient]((actor.action_space.shape[0] - 1,))
        return actor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "decision_gradient": self.decision_gradient}


def decision_wrapper(env: Any) -> Optional[AgentDecisionWrapper]:
    """The :class:`AgentDecisionWrapper` inside a (vectorised) training env, or None where it cannot be reached."""
    inner = getattr(env, "envs", [env])[0] if env is not None else None
    return unwrap_wrapper(inner, AgentDecisionWrapper) if inner is not None else None  # type: ignore[arg-type]


class AgentDecisionMixin:
    """Shared by :class:`AgentDecisionDDPG` and :class:`AgentDecisionTD3`: preset, policy and switch settings.

    ``baseline``, ``eta`` and ``decision_map`` are read from the env's :class:`AgentDecisionWrapper` when
    not given, and kept with the model, so ``CombinedPolicy(model)`` deploys it as it was trained.
    """

    policy_aliases = {"MlpPolicy": AgentDecisionPolicy}
    switch_kind = "agent"
    _preset_critics: bool = True

    def __init__(
        self,
        policy: Any,
        env: Any,
        preset: str = "default",
        decision_gradient: Optional[str] = None,
        baseline: Optional[ControllerLike] = None,
        eta: Optional[float] = None,
        decision_map: Optional[str] = None,
        warmup: str = "switch",
        decision_init: str = "random",
        gate: Any = "preset",
        handover: Any = None,
        learning_starts: Optional[int] = None,
        action_noise: Any = "preset",
        policy_kwargs: Optional[dict[str, Any]] = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        self.preset = check_preset(preset)
        kwargs.update(library_sb3_kwargs(self.preset, env, learning_starts, action_noise, deterministic=True))
        self._init_gate(gate, AGENT_DECISION_PRESETS[self.preset]["gate"], loading=not _init_setup_model, handover=handover)
        self.warmup = check_choice("warmup", warmup, WARMUPS)
        self.decision_init = check_choice("decision_init", decision_init, DECISION_INITS)
        settings = AGENT_DECISION_PRESETS[self.preset]
        policy_kwargs = dict(policy_kwargs or {})
        policy_kwargs.setdefault("decision_gradient", decision_gradient or settings["decision_gradient"])
        if decision_gradient is not None and policy_kwargs["decision_gradient"] != decision_gradient:
            raise ValueError(
                f"decision_gradient={decision_gradient!r} disagrees with policy_kwargs['decision_gradient']={policy_kwargs['decision_gradient']!r}"
            )
        if self._preset_critics:
            policy_kwargs.setdefault("n_critics", settings["n_critics"])
        if _init_setup_model:
            wrapper = decision_wrapper(env)
            if wrapper is None and (baseline is None or eta is None):
                raise ValueError(
                    f"{type(self).__name__} trains on an env wrapped for the agent switch: "
                    "make_shadow_env(env, controller, switch='agent') (or pass baseline= and eta= for a vectorised env it cannot look into)"
                )
            self.baseline = baseline if baseline is not None else wrapper.controller  # type: ignore[union-attr]
            check_same_controller(env, self.baseline, type(self).__name__)
            self.eta = float(eta if eta is not None else wrapper.eta)  # type: ignore[union-attr]
            self.decision_map = decision_map or (wrapper.mapping if wrapper is not None else "linear")
        super().__init__(policy, env, policy_kwargs=policy_kwargs, _init_setup_model=_init_setup_model, **kwargs)  # type: ignore[call-arg]
        if _init_setup_model and self.decision_init == "baseline":
            start_on_baseline(self)

    @property
    def decision_gradient(self) -> str:
        return str(self.policy_kwargs["decision_gradient"])  # type: ignore[attr-defined]

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """With ``warmup="baseline"``, the random warm-up actions carry the decision "baseline" (raw -1, a_decision 0),
        so π^b acts until learning starts and the buffer holds what ran."""
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)  # type: ignore[misc]
        if self.warmup == "baseline" and self.num_timesteps < learning_starts:  # type: ignore[attr-defined]
            action, buffer_action = action.copy(), buffer_action.copy()
            action[:, -1] = -1.0
            buffer_action[:, -1] = -1.0
        return action, buffer_action

    # the gate's hooks (shadowrl.shadow.earned)
    def _baseline_rollout_action(self, raw_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """π^b flies: its action with the decision "the baseline acts" (raw -1), as the buffer stores it."""
        space = self.action_space  # type: ignore[attr-defined]
        baseline = np.clip(act(self.baseline, raw_obs), space.low[:-1], space.high[:-1])
        action = np.concatenate([baseline, np.full((len(baseline), 1), BASELINE_DECISION)], axis=1).astype(np.float32)
        return action, self.policy.scale_action(action).astype(np.float32)  # type: ignore[attr-defined]

    def _mark_baseline_rows(self, rows: np.ndarray) -> None:
        """Nothing to mark: the env's agent switch reports who acted (``info["agent_acted"]``)."""


class AgentDecisionDDPG(EarnedControlMixin, AgentDecisionMixin, DDPG):
    """DDPG for the agent switch. ``preset="default"``: the decision bounded by inverted gradients and twin
    critics with SB3's min target (the DDPG form of the fix); ``preset="paper"``: tanh and one critic."""


class AgentDecisionTD3(EarnedControlMixin, AgentDecisionMixin, TD3):
    """TD3 for the agent switch (target smoothing, delayed actor updates, twin critics), with the decision
    bounded by inverted gradients (``preset="default"``) or tanh (``preset="paper"``)."""

    _preset_critics = False


AGENT_DECISION_ALGOS = {"ddpg": AgentDecisionDDPG, "td3": AgentDecisionTD3}


def start_on_baseline(model: Any) -> None:
    """Start the decision at "the baseline acts" in every state, as residual RL starts its residual at zero: the decision
    row of the actor's last linear layer (and its target's) gets zero weights and the bias of the stored baseline decision
    (raw -1, ``a_decision`` 0). The gradient of that row is not zero (the hidden activations times the critic's), so the
    decision still learns, and control moves to the agent only where the critic raises it above η.

    Needs a decision entry without tanh (``decision_gradient="inverting_linear"``), where the layer's output is the decision."""
    actors = [getattr(model, "actor", None), getattr(model, "actor_target", None)]
    if not all(hasattr(a, "mu") for a in actors):
        raise ValueError(f"decision_init='baseline' needs a DDPG or TD3 actor (with .mu and a target), got {type(model).__name__}")
    for actor in actors:
        if not isinstance(actor.mu[-1], InvertingLinear):
            raise ValueError(
                "decision_init='baseline' needs the decision entry bounded by inverted gradients without tanh "
                f"(decision_gradient='inverting_linear'), got {actor.mu[-1]!r}"
            )
        last = [m for m in actor.mu.modules() if isinstance(m, th.nn.Linear)][-1]
        with th.no_grad():
            last.weight[-1].zero_()
            last.bias[-1] = BASELINE_DECISION


__all__ = [
    "AGENT_DECISION_ALGOS",
    "DECISION_INITS",
    "AgentDecisionDDPG",
    "AgentDecisionPolicy",
    "AgentDecisionTD3",
    "PRESETS",
    "start_on_baseline",
]
