"""The shadow-mode parts. They know no specific env: any Gymnasium env, any batched controller."""

from shadowrl.shadow.agent_decision import AgentDecisionDDPG, AgentDecisionTD3
from shadowrl.shadow.agent_switch import AgentDecisionWrapper
from shadowrl.shadow.combined import CombinedPolicy
from shadowrl.shadow.prefix import BaselinePrefix, TTrain
from shadowrl.shadow.q_switch import QSwitchRule, ShadowDDPG, ShadowSAC, ShadowTD3
from shadowrl.shadow.wrap import make_shadow_env

__all__ = [
    "AgentDecisionDDPG",
    "AgentDecisionTD3",
    "AgentDecisionWrapper",
    "BaselinePrefix",
    "CombinedPolicy",
    "QSwitchRule",
    "ShadowDDPG",
    "ShadowSAC",
    "ShadowTD3",
    "TTrain",
    "make_shadow_env",
]
