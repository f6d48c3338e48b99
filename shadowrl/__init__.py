"""shadowrl: reinforcement learning in shadow mode (Gassert & Althoff), on Stable-Baselines3.

Three layers, imports pointing down only (checked by import-linter, ``.importlinter``):

1. the method, for any env and controller: ``shadowrl.shadow`` (prefix, both switches, their learners,
   ``CombinedPolicy``), ``peers``, ``controllers``, ``networks``, ``evaluation``, ``callbacks``, ``columns``;
2. tasks (``shadowrl.tasks``): each system's env, baseline, options and metrics;
3. the runner (``shadowrl.experiments``) and the report (``shadowrl.report``, which reads files and never trains),
   driven by ``shadowrl.cli`` and ``shadowrl.notebooks``.

The names below are the method's public API, plus the reach-avoid demo (registered as ``shadowrl/ReachAvoid-v0``).
"""

from shadowrl.controllers import Controller
from shadowrl.scenarios import SeededReset
from shadowrl.shadow import (
    AgentDecisionDDPG,
    AgentDecisionTD3,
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
from shadowrl.tasks.reach_avoid import (
    ENV_ID,
    GoToGoal,
    ReachAvoidEnv,
    go_to_goal,
    register,
)

__version__ = "0.1.0"

register()

__all__ = [
    "ENV_ID",
    "AgentDecisionDDPG",
    "AgentDecisionTD3",
    "AgentDecisionWrapper",
    "BaselinePrefix",
    "CombinedPolicy",
    "Controller",
    "GoToGoal",
    "QSwitchRule",
    "SeededReset",
    "ReachAvoidEnv",
    "ShadowDDPG",
    "ShadowSAC",
    "ShadowTD3",
    "TTrain",
    "go_to_goal",
    "make_shadow_env",
]
