"""Assemble a training env for shadow mode from any Gymnasium env and controller."""

from __future__ import annotations

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor

from shadowrl.controllers import ControllerLike
from shadowrl.shadow.agent_switch import AgentDecisionWrapper
from shadowrl.shadow.prefix import BaselinePrefix, TTrain

SWITCH_TYPES = ("none", "agent", "q")


def make_shadow_env(
    env: gym.Env,
    controller: ControllerLike,
    switch: str = "q",
    t_train: TTrain = TTrain(),
    eta: float = 0.5,
    lam: float = 0.0,
    record_prefix: bool = False,
    decision_rule: str = "threshold",
    decision_map: str = "linear",
) -> gym.Env:
    """``env`` -> baseline prefix -> (agent-decision wrapper for ``switch="agent"``) -> SB3 ``Monitor``.

    ``switch="none"`` (plain RL) and ``"q"`` (the switch lives in the algorithm) leave the action
    space as it is. ``eta``, ``lam``, ``decision_rule`` and ``decision_map`` configure the agent switch
    (:class:`AgentDecisionWrapper`'s ``rule`` and ``mapping``); with another switch they are an error, not ignored. The prefix is applied for every switch type, ``"none"`` included, unless
    ``t_train.dist == "none"``.
    """
    if switch not in SWITCH_TYPES:
        raise ValueError(f"switch must be one of {SWITCH_TYPES}, got {switch!r}")
    if switch != "agent":
        given = {"eta": (eta, 0.5), "lam": (lam, 0.0), "decision_rule": (decision_rule, "threshold"), "decision_map": (decision_map, "linear")}
        ignored = [name for name, (value, default) in given.items() if value != default]
        if ignored:
            raise ValueError(
                f"make_shadow_env: {', '.join(ignored)} configure the agent switch and would be ignored with "
                f"switch={switch!r}; leave them out, or use switch='agent'"
            )
    wrapped: gym.Env = BaselinePrefix(env, controller, t_train, record=record_prefix)
    if switch == "agent":
        wrapped = AgentDecisionWrapper(wrapped, controller, eta=eta, lam=lam, rule=decision_rule, mapping=decision_map)
    return Monitor(wrapped)
