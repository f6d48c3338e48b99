"""The groups of an :class:`~shadowrl.experiments.config.ExperimentConfig`: SB3's own keyword arguments, the Q switch's
settings, the agent switch's and the peer's. Each group validates itself; the config holds a switch's group only where
that switch runs.

The stored form of a config (``meta.json``, the hash, profiles' YAML) stays flat, one name per setting
(``q_margin``, ``lam``, ``jsrl_max_horizon``): :data:`FLAT` maps each flat name to its group and field.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Optional

from shadowrl.shadow.agent_decision import DECISION_INITS
from shadowrl.shadow.agent_switch import DECISION_GRADIENTS, DECISION_MAPS, DECISION_RULES
from shadowrl.shadow.calibration import ERROR_MEASURES
from shadowrl.shadow.q_switch import QSwitchRule

PEERS = ("jsrl_curriculum", "jsrl_random", "residual")
RESIDUAL_INITS = ("zero", "default")


def fail(name: str, allowed: str, value: Any) -> None:
    """The error every check raises, naming the setting as a profile or ``meta.json`` writes it."""
    raise ValueError(f"ExperimentConfig.{name} must be {allowed}, got {value!r}")


def is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf")


@dataclass(frozen=True)
class SB3Settings:
    """SB3's keyword arguments, passed through to the algorithm as rl-baselines3-zoo passes its hyperparameters."""

    learning_rate: float = 1e-3
    """Adam learning rate, > 0."""
    batch_size: int = 256
    """Minibatch size, >= 1."""
    buffer_size: int = 1_000_000
    """Replay buffer size, >= 1."""
    learning_starts: int = 1_000
    """Random-action warm-up steps before learning, >= 0."""
    train_freq: int = 1
    """Update the model every ``train_freq`` units of ``train_freq_unit`` (off-policy), >= 1."""
    train_freq_unit: str = "step"
    """``step`` or ``episode`` (SB3 before 2.3 defaulted DDPG/TD3 to one episode)."""
    gradient_steps: int = 1
    """Gradient steps per update, >= 1, or -1 for as many as environment steps collected."""
    gamma: float = 0.99
    """Discount factor in (0, 1]."""
    tau: float = 0.005
    """Polyak coefficient in (0, 1]."""
    action_noise: float = 0.1
    """Std of Gaussian exploration noise on scaled actions (DDPG/TD3), >= 0."""
    n_critics: Optional[int] = None
    """Critics of DDPG/TD3/SAC (>= 1); ``None`` keeps SB3's default (DDPG 1, TD3 and SAC 2)."""

    def __post_init__(self) -> None:
        for name in ("batch_size", "buffer_size", "train_freq"):
            if not (is_int(getattr(self, name)) and getattr(self, name) >= 1):
                fail(name, "an integer >= 1", getattr(self, name))
        if not (is_int(self.learning_starts) and self.learning_starts >= 0):
            fail("learning_starts", "an integer >= 0", self.learning_starts)
        if self.train_freq_unit not in ("step", "episode"):
            fail("train_freq_unit", "'step' or 'episode'", self.train_freq_unit)
        if not (is_int(self.gradient_steps) and (self.gradient_steps >= 1 or self.gradient_steps == -1)):
            fail("gradient_steps", "an integer >= 1, or -1", self.gradient_steps)
        if not (is_num(self.learning_rate) and self.learning_rate > 0):
            fail("learning_rate", "a number > 0", self.learning_rate)
        if not (is_num(self.gamma) and 0 < self.gamma <= 1):
            fail("gamma", "a number in (0, 1]", self.gamma)
        if not (is_num(self.tau) and 0 < self.tau <= 1):
            fail("tau", "a number in (0, 1]", self.tau)
        if not (is_num(self.action_noise) and self.action_noise >= 0):
            fail("action_noise", "a number >= 0", self.action_noise)
        if self.n_critics is not None and not (is_int(self.n_critics) and self.n_critics >= 1):
            fail("n_critics", "None or an integer >= 1", self.n_critics)


@dataclass(frozen=True)
class QSwitchSettings:
    """The Q switch: its rule (:class:`~shadowrl.shadow.q_switch.QSwitchRule`) and the do-no-harm options of issue 39."""

    margin: float = 0.0
    """The agent acts if ``Q(s,a^a) > Q(s,a^b) + margin``; >= 0."""
    bootstrap: str = "actor"
    """Critic target: ``actor`` (SB3/paper) or ``switch`` (combined policy)."""
    reduction: str = "q1"
    """Twin critics: ``q1``, ``min``, ``mean``, ``agree`` or ``lcb`` (ensemble mean minus ``k`` std)."""
    critic: str = "online"
    """``online`` or ``target`` critic decides."""
    k: float = 1.0
    """``reduction="lcb"``: how many ensemble standard deviations the agent's mean must clear the baseline's by; >= 0."""
    bc: Optional[float] = None
    """DDPG/TD3: TD3+BC's weight alpha on the actor's pull towards π^b's action; ``None``: SB3's actor loss."""
    calibrated: Optional[float] = None
    """The agent must also beat π^b by this many times the critic's error on what ran (``None``: only ``margin``)."""
    floor: Optional[float] = None
    """The agent may act only where ``Q(s, a^b)`` plus twice the critic's error on what ran is below this (return units); ``None``: everywhere."""
    floor_error: str = "step"
    """With ``floor``: the error its gate adds, of single steps (``step``) or of the critic's mean over an episode (``episode``)."""
    residual: Optional[float] = None
    """DDPG/TD3: the agent proposes ``clip(a^b + residual * mu(s))``, a residual that starts at zero; ``None``: its own action."""

    def __post_init__(self) -> None:
        try:
            self.rule  # noqa: B018  (QSwitchRule validates the rule's five settings, naming each q_ field)
        except ValueError as exc:
            raise ValueError(f"ExperimentConfig.{exc}") from None
        if self.k != 1.0 and self.reduction != "lcb":
            fail("q_k", "1.0 (its default) unless q_reduction='lcb'", self.k)
        for name in ("bc", "calibrated", "residual"):
            value = getattr(self, name)
            if value is not None and not (is_num(value) and value > 0):
                fail(f"q_{name}", "None or a number > 0", value)
        if self.floor is not None and not is_num(self.floor):
            fail("q_floor", "None or a finite number (return units)", self.floor)
        if self.floor_error not in ERROR_MEASURES or (self.floor_error != "step" and self.floor is None):
            fail("q_floor_error", f"one of {ERROR_MEASURES}, and 'step' unless q_floor is set", self.floor_error)

    @property
    def rule(self) -> QSwitchRule:
        return QSwitchRule(margin=self.margin, bootstrap=self.bootstrap, reduction=self.reduction, critic=self.critic, k=self.k)


@dataclass(frozen=True)
class AgentSwitchSettings:
    """The agent switch (the paper's extra action ``a_decision``)."""

    lam: float = 0.0
    """Regularisation strength lambda >= 0 of ``-lam * ||a^a - a^b||``."""
    eta: float = 0.5
    """Threshold in [0, 1] on ``a_decision``."""
    decision_rule: str = "threshold"
    """In training: ``threshold`` (a^a runs if a_decision > eta) or ``bernoulli`` (with probability a_decision); evaluation always thresholds."""
    decision_map: str = "linear"
    """Raw decision output in [-1, 1] to a_decision by ``linear`` ((raw+1)/2) or ``clip`` (clip(raw, 0, 1))."""
    decision_gradient: str = "plain"
    """DDPG/TD3: ``plain``; ``inverting`` gradients after the decision's tanh; or ``inverting_linear``, Hausknecht &
    Stone's (2016) form: no tanh on the decision entry, inverted gradients bound it (``shadowrl.networks``)."""
    decision_noise: Optional[float] = None
    """Std of the exploration noise on the decision entry (DDPG/TD3); ``None`` uses ``action_noise``."""
    decision_init: str = "random"
    """DDPG/TD3 with ``decision_gradient="inverting_linear"``: ``random`` (SB3's initialisation) or ``baseline``, the
    untrained decision says "the baseline acts" everywhere (:func:`shadowrl.shadow.agent_decision.start_on_baseline`)."""

    def __post_init__(self) -> None:
        if not (is_num(self.lam) and self.lam >= 0):
            fail("lam", "a number >= 0", self.lam)
        if not (is_num(self.eta) and 0 <= self.eta <= 1):
            fail("eta", "a number in [0, 1]", self.eta)
        for name, allowed in (
            ("decision_rule", DECISION_RULES),
            ("decision_map", DECISION_MAPS),
            ("decision_gradient", DECISION_GRADIENTS),
            ("decision_init", DECISION_INITS),
        ):
            if getattr(self, name) not in allowed:
                fail(name, f"one of {allowed}", getattr(self, name))
        if self.decision_noise is not None and not (is_num(self.decision_noise) and self.decision_noise >= 0):
            fail("decision_noise", "None or a number >= 0", self.decision_noise)
        if self.decision_init == "baseline" and self.decision_gradient != "inverting_linear":
            fail("decision_init", "'random' unless decision_gradient='inverting_linear' (the decision entry without tanh)", self.decision_init)


@dataclass(frozen=True)
class PeerSettings:
    """A peer of shadow mode that replaces the switch: jump-start RL or residual RL."""

    kind: str
    """``jsrl_curriculum``, ``jsrl_random`` (jump-start RL) or ``residual``."""
    jsrl_max_horizon: int = 50
    """Jump-start RL: the guide's longest horizon H (steps), >= 1."""
    jsrl_stages: int = 10
    """Jump-start RL, curriculum: stages from H down to 0, >= 1."""
    jsrl_tolerance: float = 0.05
    """Jump-start RL, curriculum: move a stage down when the evaluation return is within this (relative) of the best, in [0, 1]."""
    residual_scale: float = 1.0
    """Residual RL: the executed action is clip(a^b + residual_scale * a^r), > 0."""
    residual_init: str = "zero"
    """Residual RL: ``zero`` starts the residual at 0 (Silver et al. 2018; the first policy is the baseline),
    ``default`` keeps SB3's initialisation of the actor's last layer."""

    def __post_init__(self) -> None:
        if self.kind not in PEERS:
            fail("peer", f"None or one of {PEERS}", self.kind)
        if not (is_int(self.jsrl_max_horizon) and self.jsrl_max_horizon >= 1):
            fail("jsrl_max_horizon", "an integer >= 1", self.jsrl_max_horizon)
        if not (is_int(self.jsrl_stages) and self.jsrl_stages >= 1):
            fail("jsrl_stages", "an integer >= 1", self.jsrl_stages)
        if not (is_num(self.jsrl_tolerance) and 0 <= self.jsrl_tolerance <= 1):
            fail("jsrl_tolerance", "a number in [0, 1]", self.jsrl_tolerance)
        if not (is_num(self.residual_scale) and self.residual_scale > 0):
            fail("residual_scale", "a number > 0", self.residual_scale)
        if self.residual_init not in RESIDUAL_INITS:
            fail("residual_init", f"one of {RESIDUAL_INITS}", self.residual_init)
        if self.residual_init != "zero" and self.kind != "residual":
            fail("residual_init", "'zero' (its default) unless peer='residual'", self.residual_init)

    @property
    def jump_start(self) -> bool:
        return self.kind.startswith("jsrl")


GROUPS: dict[str, type] = {"sb3": SB3Settings, "q": QSwitchSettings, "agent": AgentSwitchSettings, "peer": PeerSettings}
"""The config's group fields and their classes."""


def _flat_name(group: str, field: str) -> str:
    if group == "q":
        return f"q_{field}"
    return "peer" if (group, field) == ("peer", "kind") else field


FLAT: dict[str, tuple[str, str]] = {_flat_name(g, f.name): (g, f.name) for g, cls in GROUPS.items() for f in dataclasses.fields(cls)}
"""Flat name -> (group, field): ``q_margin`` -> ``("q", "margin")``, ``peer`` -> ``("peer", "kind")``."""

FLAT_DEFAULTS: dict[str, Any] = {
    _flat_name(g, f.name): None if f.default is dataclasses.MISSING else f.default for g, cls in GROUPS.items() for f in dataclasses.fields(cls)
}
"""Every flat setting's default (a peer's ``kind``: None, no peer)."""


def flatten(group: str, settings: Any) -> dict[str, Any]:
    """A group's settings under their flat names; ``None`` (the group does not run) gives its defaults."""
    names = {flat: field for flat, (g, field) in FLAT.items() if g == group}
    if settings is None:
        return {flat: FLAT_DEFAULTS[flat] for flat in names}
    return {flat: getattr(settings, field) for flat, field in names.items()}
