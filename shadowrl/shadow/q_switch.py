"""Control authority by Q-value (paper Sec. 4.1.2) for SB3's off-policy actor-critic algorithms.

At every step the agent's action ``a^a`` runs only if ``Q(s, a^a) > Q(s, a^b) + margin``, where
``a^b`` is the baseline's action; both Q-values come from the critic on *scaled* actions, under
``no_grad``. The replay buffer stores the action that actually ran.

The paper's plain rule is ``margin=0``, ``bootstrap="actor"`` (the critic's target is SB3's
usual ``Q'(s', mu'(s'))``), ``preset="paper"``. That rule lets the agent take over almost everywhere in our
tests (see ``docs/q_switch.md``), so the classes default to ``preset="default"`` and also offer:

- ``bootstrap="switch"``: the critic's target evaluates the *combined* policy at ``s'``:
  ``y = r + gamma * Q'(s', c(s'))`` with ``c(s')`` chosen between ``mu'(s')`` and ``a^b(s')`` by
  the same rule on the target critic. Then Q estimates the value of what actually runs.
- ``margin > 0``: the agent must beat the baseline by ``margin`` (in return units); ties, where
  the critic cannot tell ``a^a`` from ``a^b``, go to the baseline.
- ``store_prefix=True``: also store the baseline-prefix transitions of every episode (the env
  must be wrapped in ``BaselinePrefix(..., record=True)``); by default the learner never sees them.
- ``reduction``: how twin critics (TD3, SAC) are combined in the decision: ``"q1"`` (SB3's actor
  loss uses Q1 for TD3), ``"min"`` (pessimistic, as in the TD3 target), ``"mean"``, or ``"agree"``: the agent
  acts only where *both* critics prefer its action, ``min_i Q_i(s, a^a) > max_i Q_i(s, a^b) + margin``. Where the
  critics disagree about an action (one they have not learned, such as an untrained actor's), the baseline keeps
  control; the TD target then values the combined policy by the same choice. ``"lcb"``: an uncertainty gate over an
  ensemble of critics (TS2C, Xue et al. 2023): the agent acts only where ``mean_i Q_i(s, a^a) - k * std_i Q_i(s, a^a)
  > mean_i Q_i(s, a^b) + margin``; ``k`` is its one setting.

The do-no-harm gates (``q_calibrated``, ``q_floor``, ``residual``, ``q_bc``) live in :mod:`shadowrl.shadow.harm_gates`;
the episode gate and the handover over the whole switch in :mod:`shadowrl.shadow.earned`. The switch itself is
:meth:`QSwitchMixin.decide` and :meth:`QSwitchMixin._sample_action`; its TD target is :func:`td_target`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Optional

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import DDPG, SAC, TD3
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional as F

from shadowrl.controllers import ControllerLike, act
from shadowrl.shadow.choices import WARMUPS, check_choice
from shadowrl.shadow.earned import EarnedControlMixin, check_same_controller, library_sb3_kwargs
from shadowrl.shadow.harm_gates import HarmGatesMixin, actor_objective
from shadowrl.shadow.prefix import store_prefix_transitions

BOOTSTRAPS = ("actor", "switch")
REDUCTIONS = ("q1", "min", "mean", "agree", "lcb")
SIDES = ("agent", "baseline")
SIDE_FREE_REDUCTIONS = ("q1", "min", "mean")
"""The reductions that read the agent's and the baseline's action alike (row by row, so one call covers both)."""
DECISION_CRITICS = ("online", "target")
Q_WARMUPS = WARMUPS + ("learned",)
"""The Q switch also offers ``learned``: π^b acts until learning starts *and* the learner has made its first update, so
no decision is read off a critic that has never been trained (with ``train_freq`` in episodes, one more episode)."""


@dataclass(frozen=True)
class QSwitchRule:
    """How the Q switch decides; ``QSwitchRule()`` is the paper's plain rule."""

    margin: float = 0.0
    """The agent acts only if ``Q(s, a^a) > Q(s, a^b) + margin``; >= 0, in return units."""
    bootstrap: str = "actor"
    """Critic target: ``"actor"`` (SB3 default, the paper) or ``"switch"`` (the combined policy)."""
    reduction: str = "q1"
    """Twin critics in the decision: ``"q1"``, ``"min"``, ``"mean"`` or ``"agree"`` (the agent's action by their
    minimum, the baseline's by their maximum)."""
    critic: str = "online"
    """Which critic decides during rollouts and evaluation: ``"online"`` or ``"target"``."""
    k: float = 1.0
    """``reduction="lcb"``: how many ensemble standard deviations the agent's value must clear; >= 0."""

    def __post_init__(self) -> None:
        if not (isinstance(self.margin, (int, float)) and np.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"q_margin must be a finite number >= 0, got {self.margin!r}")
        if self.bootstrap not in BOOTSTRAPS:
            raise ValueError(f"q_bootstrap must be one of {BOOTSTRAPS}, got {self.bootstrap!r}")
        if self.reduction not in REDUCTIONS:
            raise ValueError(f"q_reduction must be one of {REDUCTIONS}, got {self.reduction!r}")
        if self.critic not in DECISION_CRITICS:
            raise ValueError(f"q_critic must be one of {DECISION_CRITICS}, got {self.critic!r}")
        if not (isinstance(self.k, (int, float)) and not isinstance(self.k, bool) and np.isfinite(self.k) and self.k >= 0):
            raise ValueError(f"q_k must be a finite number >= 0, got {self.k!r}")

    def reduce(self, q_values: tuple[th.Tensor, ...], side: str = "agent") -> th.Tensor:
        """One value per row from the critics' values of the ``side``'s action (``"agent"`` or ``"baseline"``)."""
        if self.reduction == "q1":
            return q_values[0]
        stacked = th.cat(q_values, dim=1)
        if self.reduction == "min" or (self.reduction == "agree" and check_side(side) == "agent"):
            return stacked.min(dim=1, keepdim=True).values
        if self.reduction == "agree":
            return stacked.max(dim=1, keepdim=True).values
        mean = stacked.mean(dim=1, keepdim=True)
        if self.reduction == "lcb" and check_side(side) == "agent":
            return mean - self.k * stacked.std(dim=1, unbiased=False, keepdim=True)
        return mean

    def target_reduce(self, q_values: tuple[th.Tensor, ...], side: str) -> th.Tensor:
        """The value the TD target's branch choice reads: the minimum SB3 applies to the target critics, or, under
        ``"agree"``, the rollout rule's own reduction, so the target values the policy that actually runs."""
        return self.reduce(q_values, side) if self.reduction in ("agree", "lcb") else _target_min(q_values)

    def agent_acts(self, q_agent: th.Tensor, q_baseline: th.Tensor, margin: Optional[float] = None) -> th.Tensor:
        """``q_agent > q_baseline + margin``; ``margin`` defaults to the rule's (a calibrated switch passes its own)."""
        return q_agent > q_baseline + (self.margin if margin is None else margin)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def check_side(side: str) -> str:
    return check_choice("side", side, SIDES)


def _target_min(q_values: tuple[th.Tensor, ...]) -> th.Tensor:
    """The reduction SB3's TD3/SAC/DDPG ``train()`` applies to the target critics: the minimum."""
    return th.cat(q_values, dim=1).min(dim=1, keepdim=True).values


def combined_target_values(algo: "QSwitchMixin", critic_target: th.nn.Module, next_obs: th.Tensor, next_actions: th.Tensor) -> tuple[th.Tensor, ...]:
    """Per target critic, its value of whichever of ``mu'(s') [+ noise]`` and ``a^b(s')`` the switch would run at ``s'``.

    The branch is chosen on the twin minimum SB3 applies next (or, under ``"agree"`` and ``"lcb"``, by the rollout rule's
    own reduction), so the minimum of these values is ``min_i Q'_i(s', c(s'))`` for one consistent ``c(s')``: the TD
    target then values the combined policy that actually runs. One forward pass covers both candidate actions.
    """
    rule = algo.q_rule
    baseline = algo._baseline_scaled_tensor(next_obs)
    n = next_obs.shape[0]
    both = critic_target(th.cat([next_obs, next_obs]), th.cat([next_actions, baseline]))
    q_agent, q_baseline = tuple(q[:n] for q in both), tuple(q[n:] for q in both)
    agent = algo.agent_runs(rule.target_reduce(q_agent, "agent"), rule.target_reduce(q_baseline, "baseline"))
    algo._target_agent_share.append(float(agent.float().mean()))
    return tuple(th.where(agent, qa, qb) for qa, qb in zip(q_agent, q_baseline))


def td_target(
    algo: "QSwitchMixin",
    rewards: th.Tensor,
    dones: th.Tensor,
    discounts: Any,
    next_obs: th.Tensor,
    next_actions: th.Tensor,
    entropy: Optional[th.Tensor] = None,
) -> th.Tensor:
    """The critic's TD target, ``y = r + (1 - d) * gamma * (min_i Q'_i(s', a') - entropy)``: with ``bootstrap="actor"``
    ``a'`` is the target actor's (SB3's, the paper's), with ``"switch"`` the combined policy's
    (:func:`combined_target_values`). ``entropy`` is SAC's ``alpha * log pi(a'|s')`` (the actor's, also where π^b's
    action is valued: an approximation); DDPG and TD3 have none."""
    if algo.q_rule.bootstrap == "switch":
        values = combined_target_values(algo, algo.critic_target, next_obs, next_actions)  # type: ignore[attr-defined]
    else:
        values = algo.critic_target(next_obs, next_actions)  # type: ignore[attr-defined]
    next_q, _ = th.min(th.cat(values, dim=1), dim=1, keepdim=True)
    if entropy is not None:
        next_q = next_q - entropy
    return rewards + (1 - dones) * discounts * next_q


Q_SWITCH_PRESETS: dict[str, dict[str, Any]] = {
    "default": {"q_margin": 0.0, "q_bootstrap": "switch", "q_reduction": "min", "q_critic": "online", "n_critics": 2, "gate": "episode"},
    "paper": {"q_margin": 0.0, "q_bootstrap": "actor", "q_reduction": "q1", "q_critic": "online", "n_critics": None, "gate": None},
}
"""The rule each preset names. ``default``: the critic values the combined policy and twin critics decide by
their minimum (docs/q_switch.md: chosen on seeds 0-1, confirmed on held-out seeds 5-9), under the episode gate, so no
action the learner has not earned reaches the system (:mod:`shadowrl.shadow.earned`); ``paper``: the
paper's plain rule with the algorithm's own critics (``None``: SB3's default, one for DDPG) and no gate."""


class QSwitchMixin(HarmGatesMixin):
    """Adds the Q switch to an SB3 off-policy algorithm with a continuous critic (DDPG, TD3, SAC).

    ``preset`` fills every rule argument left as ``None`` (and ``n_critics`` where ``policy_kwargs`` lacks it):
    ``"default"`` is the rule confirmed to learn here, ``"paper"`` the paper's plain rule.
    """

    q_rule: QSwitchRule
    baseline: Optional[ControllerLike]
    switch_kind = "q"

    def __init__(
        self,
        policy: Any,
        env: Any,
        baseline: Optional[ControllerLike] = None,
        q_margin: Optional[float] = None,
        q_bootstrap: Optional[str] = None,
        q_reduction: Optional[str] = None,
        q_critic: Optional[str] = None,
        q_k: float = 1.0,
        residual: Optional[float] = None,
        q_bc: Optional[float] = None,
        q_calibrated: Optional[float] = None,
        q_floor: Optional[float] = None,
        q_floor_error: str = "step",
        store_prefix: bool = False,
        preset: str = "default",
        warmup: str = "switch",
        gate: Any = "preset",
        handover: Any = None,
        learning_starts: Optional[int] = None,
        action_noise: Any = "preset",
        policy_kwargs: Optional[dict[str, Any]] = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        self.warmup = check_choice("warmup", warmup, Q_WARMUPS)
        kwargs.update(library_sb3_kwargs(preset, env, learning_starts, action_noise, deterministic=not issubclass(type(self), SAC)))
        if preset not in Q_SWITCH_PRESETS:
            raise ValueError(f"preset must be one of {tuple(Q_SWITCH_PRESETS)}, got {preset!r}")
        settings = Q_SWITCH_PRESETS[preset]
        self.preset = preset
        # safe by construction unless the paper's reading is asked for: the episode gate (shadowrl.shadow.earned)
        self._init_gate(gate, settings["gate"], loading=not _init_setup_model, handover=handover)
        q_margin = settings["q_margin"] if q_margin is None else q_margin
        q_bootstrap = q_bootstrap or settings["q_bootstrap"]
        q_reduction = q_reduction or settings["q_reduction"]
        q_critic = q_critic or settings["q_critic"]
        policy_kwargs = dict(policy_kwargs or {})
        if settings["n_critics"] is not None:
            policy_kwargs.setdefault("n_critics", settings["n_critics"])
        kwargs["policy_kwargs"] = policy_kwargs
        if _init_setup_model and baseline is None:
            raise ValueError("baseline (a batched controller obs -> action) is required")
        self.baseline = baseline
        self.q_rule = QSwitchRule(margin=float(q_margin), bootstrap=q_bootstrap, reduction=q_reduction, critic=q_critic, k=q_k)
        self._init_harm_gates(residual, q_bc, q_calibrated, q_floor, q_floor_error)
        self.store_prefix = bool(store_prefix)
        self.last_agent_acted: Optional[np.ndarray] = None
        self._target_agent_share: list[float] = []
        super().__init__(policy, env, _init_setup_model=_init_setup_model, **kwargs)  # type: ignore[call-arg]
        self._init_calibration()
        if _init_setup_model:
            check_same_controller(self.env, self.baseline, type(self).__name__)  # type: ignore[attr-defined]
        if _init_setup_model and not isinstance(self.action_space, spaces.Box):
            raise ValueError(f"the Q switch needs a Box action space, got {self.action_space}")
        if _init_setup_model and self.q_rule.reduction in ("agree", "lcb") and getattr(self.critic, "n_critics", 1) < 2:  # type: ignore[attr-defined]
            raise ValueError(
                f"q_reduction={self.q_rule.reduction!r} needs two or more critics, got n_critics="
                f"{getattr(self.critic, 'n_critics', 1)}; set policy_kwargs={{'n_critics': 2}}"
            )

    def _setup_model(self) -> None:
        super()._setup_model()  # type: ignore[misc]
        self._setup_residual()

    # -------------------------------------------------------------- helpers
    def baseline_action(self, raw_obs: np.ndarray) -> np.ndarray:
        """The baseline's action for raw (batched) observations, clipped to the action bounds."""
        assert self.baseline is not None, "no baseline controller set"
        space = self.action_space  # type: ignore[attr-defined]
        return np.minimum(np.maximum(act(self.baseline, raw_obs), space.low), space.high)  # np.clip's value, a third of its cost

    def _baseline_scaled_tensor(self, obs: th.Tensor) -> th.Tensor:
        raw = self._raw_obs(obs.detach().cpu().numpy())
        scaled = self.policy.scale_action(self.baseline_action(raw))  # type: ignore[attr-defined]
        return th.as_tensor(scaled, dtype=obs.dtype, device=obs.device)

    def _decision_critic(self) -> th.nn.Module:
        return self.critic if self.q_rule.critic == "online" else self.critic_target  # type: ignore[attr-defined]

    def critic_values(self, obs: np.ndarray, scaled_actions: np.ndarray, which: str = "decision") -> tuple[th.Tensor, ...]:
        """Every critic's value of (batched) observations and scaled actions, one ``(n, 1)`` tensor per critic."""
        critic = self._decision_critic() if which == "decision" else getattr(self, which)
        with th.no_grad():
            return tuple(critic(self._obs_tensor(obs), th.as_tensor(np.asarray(scaled_actions), dtype=th.float32, device=self.device)))  # type: ignore[attr-defined]

    def _obs_tensor(self, obs: np.ndarray) -> th.Tensor:
        """SB3's ``obs_to_tensor`` without its per-call checks where the observations are a plain batched ``Box`` array
        (the rollout's every step); images and dicts go through SB3's, which transposes and copies them."""
        space = self.observation_space  # type: ignore[attr-defined]
        if isinstance(obs, np.ndarray) and isinstance(space, spaces.Box) and not is_image_space(space) and obs.shape[1:] == space.shape:
            return th.as_tensor(obs, device=self.device)  # type: ignore[attr-defined]
        return self.policy.obs_to_tensor(obs)[0]  # type: ignore[attr-defined]

    def q_values(self, obs: np.ndarray, scaled_actions: np.ndarray, which: str = "decision", side: str = "agent") -> np.ndarray:
        """Reduced Q-values (per ``q_reduction``, read as the ``side``'s action) of (batched) observations and scaled actions."""
        return self.q_rule.reduce(self.critic_values(obs, scaled_actions, which), side).cpu().numpy()[:, 0]

    def q_pair(self, obs: np.ndarray, agent_scaled: np.ndarray, baseline_scaled: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(Q(s, a^a), Q(s, a^b))`` per row, each reduced as its side's, from one critic call on the stacked batch (and,
        where the reduction reads both sides alike, one reduction and one copy out of torch)."""
        obs_b = np.asarray(obs)
        obs_b = obs_b if obs_b.ndim > 1 else obs_b[None]
        n = len(obs_b)
        q = self.critic_values(np.concatenate([obs_b, obs_b]), np.concatenate([np.atleast_2d(agent_scaled), np.atleast_2d(baseline_scaled)]))
        reduce = self.q_rule.reduce
        if self.q_rule.reduction in SIDE_FREE_REDUCTIONS:
            both = reduce(q).cpu().numpy()[:, 0]
            return both[:n], both[n:]
        return reduce(tuple(v[:n] for v in q), "agent").cpu().numpy()[:, 0], reduce(tuple(v[n:] for v in q), "baseline").cpu().numpy()[:, 0]

    def agent_runs(self, q_agent: Any, q_baseline: Any) -> Any:
        """The rule on reduced values, for the rollout and the TD target alike: ``Q(s, a^a) > Q(s, a^b) + margin``, and
        with ``q_floor`` only where the floor is open (:meth:`floor_open`). Rows of numpy arrays or tensors."""
        acted = self.q_rule.agent_acts(q_agent, q_baseline, self.margin())
        return acted & self.floor_open(q_baseline) if self.q_floor is not None else acted

    def decide(self, obs: np.ndarray, agent_scaled: np.ndarray, baseline_scaled: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The switch: ``(acted, q_agent, q_baseline)`` per row, ``acted`` where ``Q(s, a^a) > Q(s, a^b) + margin`` (and the
        floor is open, :meth:`floor_open`), each value reduced over the critics as its side's (``q_reduction``). ``obs``
        as the policy sees it, actions scaled."""
        q_agent, q_baseline = self.q_pair(obs, agent_scaled, baseline_scaled)
        return self.agent_runs(q_agent, q_baseline), q_agent, q_baseline

    # -------------------------------------------------------------- SB3 hooks
    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)  # type: ignore[misc]
        raw_obs = self._raw_obs(self._last_obs)  # type: ignore[attr-defined]
        baseline = self.baseline_action(raw_obs)
        baseline_scaled = self.policy.scale_action(baseline)  # type: ignore[attr-defined]
        untrained = self.warmup == "learned" and self._n_updates == 0  # type: ignore[attr-defined]
        if self.warmup != "switch" and (self.num_timesteps < learning_starts or untrained):  # type: ignore[attr-defined]
            acted = np.zeros(len(baseline), dtype=bool)  # the random warm-up actions never reach the system
        else:
            acted, _, _ = self.decide(self._last_obs, buffer_action, baseline_scaled)  # type: ignore[attr-defined]
        self.last_agent_acted = acted
        executed = np.where(acted[:, None], action, baseline).astype(action.dtype)
        executed_buffer = np.where(acted[:, None], buffer_action, baseline_scaled).astype(buffer_action.dtype)
        return executed, executed_buffer

    def _store_transition(
        self, replay_buffer: Any, buffer_action: np.ndarray, new_obs: Any, reward: np.ndarray, dones: np.ndarray, infos: list
    ) -> None:
        self._record_calibration(self._last_obs, buffer_action, reward, dones, infos)  # type: ignore[attr-defined]
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[misc]
        if self.store_prefix:
            store_prefix_transitions(self, replay_buffer, dones)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's TD3/DDPG update, line for line, with the TD target of :func:`td_target` (DDPG is TD3 with
        ``policy_delay=1`` and no target noise in SB3)."""
        self._target_agent_share = []
        self.policy.set_training_mode(True)  # type: ignore[attr-defined]
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])  # type: ignore[attr-defined]
        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1  # type: ignore[attr-defined]
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[attr-defined]
            discounts = data.discounts if data.discounts is not None else self.gamma  # type: ignore[attr-defined]
            with th.no_grad():
                noise = data.actions.clone().data.normal_(0, self.target_policy_noise)  # type: ignore[attr-defined]
                noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)  # type: ignore[attr-defined]
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)  # type: ignore[attr-defined]
                target = td_target(self, data.rewards, data.dones, discounts, data.next_observations, next_actions)
            critic_loss = sum(F.mse_loss(q, target) for q in self.critic(data.observations, data.actions))  # type: ignore[attr-defined]
            critic_losses.append(critic_loss.item())  # type: ignore[union-attr]
            self.critic.optimizer.zero_grad()  # type: ignore[attr-defined]
            critic_loss.backward()  # type: ignore[union-attr]
            self.critic.optimizer.step()  # type: ignore[attr-defined]
            if self._n_updates % self.policy_delay == 0:  # type: ignore[attr-defined]
                actor_loss = actor_objective(self, data.observations)
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()  # type: ignore[attr-defined]
                actor_loss.backward()
                self.actor.optimizer.step()  # type: ignore[attr-defined]
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)  # type: ignore[attr-defined]
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)  # type: ignore[attr-defined]
                polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)  # type: ignore[attr-defined]
                polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)  # type: ignore[attr-defined]
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")  # type: ignore[attr-defined]
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))  # type: ignore[attr-defined]
        self.logger.record("train/critic_loss", np.mean(critic_losses))  # type: ignore[attr-defined]
        self._record_switch_update()

    def _record_switch_update(self) -> None:
        """After each update, DDPG's, TD3's and SAC's alike: the TD target's agent share, and the critic's calibration
        re-checked with the updated critic (``q_floor`` and ``q_calibrated`` read it)."""
        if self._target_agent_share:
            self.logger.record("train/target_agent_share", float(np.mean(self._target_agent_share)))  # type: ignore[attr-defined]
        self._recheck_calibration()

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + ["last_agent_acted", "_target_agent_share"]  # type: ignore[misc]

    # -------------------------------------------------------------- the gate's two hooks (shadowrl.shadow.earned)
    def _baseline_rollout_action(self, raw_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """π^b flies: its action, and the same scaled for the buffer."""
        baseline = self.baseline_action(raw_obs)
        return baseline.astype(np.float32), self.policy.scale_action(baseline).astype(np.float32)  # type: ignore[attr-defined]

    def _mark_baseline_rows(self, rows: np.ndarray) -> None:
        acted = self.last_agent_acted
        acted = acted if acted is not None and len(acted) == len(rows) and not rows.all() else np.zeros(len(rows), dtype=bool)
        self.last_agent_acted = acted & ~rows


class ShadowDDPG(EarnedControlMixin, QSwitchMixin, DDPG):
    """DDPG in shadow mode with control authority by Q-value.

    ``ShadowDDPG("MlpPolicy", env, baseline=controller)`` uses the package's default rule: the critic's
    target values the combined policy, and two critics decide by their minimum (``docs/q_switch.md``), under the
    episode gate (``gate="episode"``, :mod:`shadowrl.shadow.earned`): π^b flies every episode until the learner has
    earned control from returns actually flown, and ``predict()`` is π^c. ``preset="paper"`` is the paper's plain rule
    (one critic, SB3's actor target, no gate). All other arguments are DDPG's.
    """


class ShadowTD3(EarnedControlMixin, QSwitchMixin, TD3):
    """TD3 in shadow mode with control authority by Q-value. ``q_reduction`` picks Q1 or the twin min."""


class ShadowSAC(EarnedControlMixin, QSwitchMixin, SAC):
    """SAC in shadow mode with control authority by Q-value.

    The agent's action is SAC's sample during training and its mean (``deterministic=True``) in
    evaluation. With ``q_bootstrap="switch"`` SAC's entropy bonus still uses the actor's
    log-probability, also where the baseline's action is chosen: an approximation.
    """

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SB3's SAC update, line for line, with the TD target of :func:`td_target`."""
        self._target_agent_share = []
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer] + ([self.ent_coef_optimizer] if self.ent_coef_optimizer is not None else [])
        self._update_learning_rate(optimizers)
        ent_coef_losses, ent_coefs, actor_losses, critic_losses = [], [], [], []
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = data.discounts if data.discounts is not None else self.gamma
            if self.use_sde:
                self.actor.reset_noise()
            actions_pi, log_prob = self.actor.action_log_prob(data.observations)
            log_prob = log_prob.reshape(-1, 1)
            ent_coef_loss = None
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef = th.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                ent_coef_losses.append(ent_coef_loss.item())
            else:
                ent_coef = self.ent_coef_tensor
            ent_coefs.append(ent_coef.item())
            if ent_coef_loss is not None and self.ent_coef_optimizer is not None:
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
                entropy = ent_coef * next_log_prob.reshape(-1, 1)
                target = td_target(self, data.rewards, data.dones, discounts, data.next_observations, next_actions, entropy)
            critic_loss = 0.5 * sum(F.mse_loss(q, target) for q in self.critic(data.observations, data.actions))
            critic_losses.append(critic_loss.item())  # type: ignore[union-attr]
            self.critic.optimizer.zero_grad()
            critic_loss.backward()  # type: ignore[union-attr]
            self.critic.optimizer.step()
            min_qf_pi, _ = th.min(th.cat(self.critic(data.observations, actions_pi), dim=1), dim=1, keepdim=True)
            actor_loss = (ent_coef * log_prob - min_qf_pi).mean()
            actor_losses.append(actor_loss.item())
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", np.mean(ent_coefs))
        self.logger.record("train/actor_loss", np.mean(actor_losses))
        self.logger.record("train/critic_loss", np.mean(critic_losses))
        if ent_coef_losses:
            self.logger.record("train/ent_coef_loss", np.mean(ent_coef_losses))
        self._record_switch_update()


SHADOW_ALGOS = {"ddpg": ShadowDDPG, "td3": ShadowTD3, "sac": ShadowSAC}
