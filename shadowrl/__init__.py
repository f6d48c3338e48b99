"""shadowrl: reinforcement learning in shadow mode (Gassert & Althoff), on Stable-Baselines3.

Data flow: env -> controller -> switch -> runner -> results -> notebook.
"""

from gymnasium.envs.registration import register, registry

from shadowrl.controllers import Controller, GoToGoal, go_to_goal
from shadowrl.envs import ReachAvoidEnv
from shadowrl.shadow import (
    AgentDecisionWrapper,
    BaselinePrefix,
    CombinedPolicy,
    QSwitchRule,
    ShadowDDPG,
    ShadowSAC,
    ShadowTD3,
    TTrain,
    make_shadow_env,
)

__version__ = "0.1.0"

ENV_ID = "shadowrl/ReachAvoid-v0"
if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="shadowrl.envs.reach_avoid:ReachAvoidEnv", max_episode_steps=100)

__all__ = [
    "ENV_ID",
    "AgentDecisionWrapper",
    "BaselinePrefix",
    "CombinedPolicy",
    "Controller",
    "GoToGoal",
    "QSwitchRule",
    "ReachAvoidEnv",
    "ShadowDDPG",
    "ShadowSAC",
    "ShadowTD3",
    "TTrain",
    "go_to_goal",
    "make_shadow_env",
]
