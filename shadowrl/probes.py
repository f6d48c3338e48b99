"""Why an agent-decision learner freezes, measured while it trains: the decision entry's pre-tanh value, its
saturation and the critic's gradient along it, on fixed states (an SB3 callback; the method layer).

The report reads what it writes (``shadowrl.report.diagnostics``); ``scripts/diagnose_decision.py`` trains with it.
"""

from __future__ import annotations

import csv
import os
from typing import Optional

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl.shadow.agent_switch import decision_probability

PROBE_COLUMNS = (
    "timesteps",
    "pre_tanh_mean",
    "pre_tanh_abs_mean",
    "saturated_share",
    "agent_share",
    "dq_ddecision_mean",
    "dq_ddecision_abs_mean",
    "q_act_minus_defer_mean",
    "q_act_preferred_share",
)
SATURATED = 3.0
"""|pre-tanh| above which tanh passes under 1 % of the gradient (1 - tanh(3)^2 = 0.0099)."""


def _pre_tanh(actor: th.nn.Module, obs: th.Tensor) -> th.Tensor:
    """The actor's output before its final squashing layer (SB3's ``mu`` ends with the tanh)."""
    features = actor.extract_features(obs, actor.features_extractor)
    return actor.mu[:-1](features)


class DecisionProbe(BaseCallback):
    """Records the decision entry's saturation and the critic's view of it (see the module docstring)."""

    def __init__(self, observations: np.ndarray, path: str, every: int = 250, eta: float = 0.5, decision_map: str = "linear") -> None:
        super().__init__()
        self.observations = np.asarray(observations, dtype=np.float32)
        self.path, self.every, self.eta, self.decision_map = path, int(every), float(eta), decision_map
        self._file: Optional[object] = None

    def _on_training_start(self) -> None:
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        self._file = open(self.path, "w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(PROBE_COLUMNS)
        self._probe()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            self._probe()
        return True

    def _on_training_end(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def _probe(self) -> None:
        policy = self.model.policy
        obs = th.as_tensor(self.observations, device=policy.device)
        with th.no_grad():
            pre = _pre_tanh(policy.actor, obs)
            action = policy.actor.mu[-1](pre)  # tanh, or the decision's own final layer (shadowrl.networks)
        raw = action[:, -1].cpu().numpy()
        agent = decision_probability(raw, self.decision_map) > self.eta
        a = action.clone().requires_grad_(True)
        q = policy.critic(obs, a)[0]  # the first critic: the one the actor's gradient follows in SB3
        (grad,) = th.autograd.grad(q.sum(), a)
        with th.no_grad():
            act, defer = action.clone(), action.clone()
            act[:, -1], defer[:, -1] = 1.0, -1.0
            step = (policy.critic(obs, act)[0] - policy.critic(obs, defer)[0]).squeeze(-1).cpu().numpy()
        d = pre[:, -1].cpu().numpy()
        g = grad[:, -1].cpu().numpy()
        self._writer.writerow(
            [
                self.num_timesteps,
                float(d.mean()),
                float(np.abs(d).mean()),
                float((np.abs(d) > SATURATED).mean()),
                float(agent.mean()),
                float(g.mean()),
                float(np.abs(g).mean()),
                float(step.mean()),
                float((step > 0).mean()),
            ]
        )
        self._file.flush()
