"""``ExperimentConfig``: one validated description of a training run (any seed)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Optional

from shadowrl import tasks
from shadowrl.shadow.agent_decision import AGENT_DECISION_PRESETS, DECISION_INITS, PRESETS
from shadowrl.shadow.agent_switch import (
    DECISION_GRADIENTS,
    DECISION_MAPS,
    DECISION_RULES,
)
from shadowrl.shadow.calibration import ERROR_MEASURES
from shadowrl.shadow.prefix import TTrain
from shadowrl.shadow.q_switch import (
    BOOTSTRAPS,
    DECISION_CRITICS,
    Q_SWITCH_PRESETS,
    Q_WARMUPS,
    REDUCTIONS,
    QSwitchRule,
)
from shadowrl.shadow.wrap import SWITCH_TYPES

ALGOS = ("ddpg", "td3", "sac", "ppo")
PEERS = ("jsrl_curriculum", "jsrl_random", "residual")
RESIDUAL_INITS = ("zero", "default")
OFF_POLICY = ("ddpg", "td3", "sac")


def _fail(name: str, allowed: str, value: Any) -> None:
    raise ValueError(f"ExperimentConfig.{name} must be {allowed}, got {value!r}")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf")


FIELD_GROUPS: dict[str, tuple[Any, tuple[str, ...]]] = {
    "switch='agent'": (lambda c: c.switch == "agent", ("lam", "eta")),
    "switch='q'": (lambda c: c.switch == "q", ("q_margin", "q_bootstrap", "q_reduction", "q_critic", "q_k")),
}
"""The flat fields that belong to one switch, and when that switch runs: the Q rule's own fields (``QSwitchRule``) and the
agent switch's. The do-no-harm and decision settings check themselves above. The peers' settings (``jsrl_*``,
``residual_scale``) are not here: a profile's ``defaults`` set them for every experiment, peers and switches alike."""


@dataclass(frozen=True)
class ExperimentConfig:
    """A training run on one task, minus the seed. Validated on construction."""

    name: str
    """Experiment name; also the results directory name."""
    task: str = tasks.DEFAULT_TASK
    """The system and its baseline: a key of ``shadowrl.tasks.TASKS`` (``reach_avoid``, ``pendulum``, ...)."""
    task_options: dict = field(default_factory=dict)
    """The task's options (reach-avoid: ``reward``, ``epsilon``, the obstacle placement), filled from the task's
    defaults and validated by it; an option the task lacks is an error that names it."""
    switch: str = "q"
    """Who decides who acts: ``none`` (plain RL), ``agent`` (extra action) or ``q`` (critic)."""
    preset: Optional[str] = None
    """Shadow arms: ``default`` or ``paper`` fills the switch's settings left at their field defaults from the library's own
    presets (``Q_SWITCH_PRESETS``, ``AGENT_DECISION_PRESETS``), so a run trains the learner ``ShadowDDPG(preset=...)`` or
    ``AgentDecisionDDPG(preset=...)`` builds; resolved into those fields before hashing. ``None``: the fields as given."""
    algo: str = "ddpg"
    """SB3 algorithm: ``ddpg``, ``td3``, ``sac`` (any switch) or ``ppo`` (``none``/``agent`` only)."""
    lam: float = 0.0
    """Regularisation strength lambda >= 0 of ``-lam * ||a^a - a^b||`` (agent switch only)."""
    eta: float = 0.5
    """Threshold in [0, 1] on ``a_decision`` (agent switch only)."""
    decision_rule: str = "threshold"
    """Agent switch in training: ``threshold`` (a^a runs if a_decision > eta) or ``bernoulli`` (with probability a_decision); evaluation always thresholds."""
    decision_map: str = "linear"
    """Agent switch: raw decision output in [-1, 1] to a_decision by ``linear`` ((raw+1)/2) or ``clip`` (clip(raw, 0, 1))."""
    decision_gradient: str = "plain"
    """Agent switch (DDPG/TD3): ``plain``; ``inverting`` gradients after the decision's tanh; or ``inverting_linear``,
    Hausknecht & Stone's (2016) form: no tanh on the decision entry, inverted gradients bound it (``shadowrl.networks``)."""
    decision_noise: Optional[float] = None
    """Agent switch: std of the exploration noise on the decision entry (DDPG/TD3); ``None`` uses ``action_noise``."""
    decision_init: str = "random"
    """Agent switch (DDPG/TD3, ``decision_gradient="inverting_linear"``): ``random`` (SB3's initialisation) or ``baseline``,
    the untrained decision says "the baseline acts" everywhere (:func:`shadowrl.shadow.agent_decision.start_on_baseline`)."""
    t_train: dict = field(default_factory=lambda: {"dist": "uniform", "low": 0, "high": 20})
    """Prefix length distribution, keys of :class:`shadowrl.TTrain` (dist, low, high, p)."""
    peer: Optional[str] = None
    """A peer of shadow mode instead (switch ``none``): ``jsrl_curriculum``, ``jsrl_random`` (jump-start RL) or ``residual``."""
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
    warmup: str = "switch"
    """Shadow arms (DDPG/TD3): who acts during the ``learning_starts`` random warm-up: ``switch`` (the switch decides,
    as on any step, and an untrained one hands the system random actions), ``baseline`` (π^b acts) or, for the Q switch,
    ``learned`` (π^b acts until the learner's first update too)."""
    store_prefix: bool = False
    """Also put the baseline-prefix transitions into the replay buffer (Q switch; agent switch: labelled as the baseline's decision)."""
    net_arch: tuple = (256, 256)
    """Hidden layer sizes of actor and critic, each >= 1."""
    obs_rescale: bool = False
    """Networks see the observation mapped from its Box bounds to [-1, 1]; controller and switch keep the raw one."""
    total_steps: int = 50_000
    """Learner steps per run, >= 1 (prefix steps are not counted)."""
    eval_every: int = 5_000
    """Learner steps between test-set evaluations, >= 1."""
    test_episodes: int = 100
    """Size of the fixed test set, >= 1."""
    test_seed_offset: int = 1_000_000
    """Test scenario i is ``reset(seed=test_seed_offset + i)``; another value gives a test set a choice never saw."""
    seeds: tuple = (0, 1, 2, 3, 4)
    """Training seeds, distinct integers in [0, 999999]."""
    n_critics: Optional[int] = None
    """Critics of DDPG/TD3/SAC (>= 1); ``None`` keeps SB3's default (DDPG 1, TD3 and SAC 2)."""
    q_margin: float = 0.0
    """Q switch: the agent acts if ``Q(s,a^a) > Q(s,a^b) + q_margin``; >= 0."""
    q_bootstrap: str = "actor"
    """Q switch critic target: ``actor`` (SB3/paper) or ``switch`` (combined policy)."""
    q_reduction: str = "q1"
    """Q switch with twin critics: ``q1``, ``min``, ``mean``, ``agree`` or ``lcb`` (ensemble mean minus ``q_k`` std)."""
    q_critic: str = "online"
    """Q switch: ``online`` or ``target`` critic decides."""
    q_k: float = 1.0
    """Q switch, ``q_reduction="lcb"``: the agent's ensemble mean must clear the baseline's by ``q_k`` standard deviations; >= 0."""
    q_bc: Optional[float] = None
    """Q switch (DDPG/TD3): TD3+BC's weight alpha on the actor's pull towards π^b's action; ``None``: SB3's actor loss."""
    q_calibrated: Optional[float] = None
    """Q switch: the agent must also beat π^b by this many times the critic's error on what ran (``None``: only ``q_margin``)."""
    q_floor: Optional[float] = None
    """Q switch: the agent may act only where ``Q(s, a^b)`` plus twice the critic's error on what ran is below this (return units); ``None``: everywhere."""
    q_floor_error: str = "step"
    """Q switch with ``q_floor``: the error its gate adds, of single steps (``step``) or of the critic's mean over an episode (``episode``)."""
    q_residual: Optional[float] = None
    """Q switch (DDPG/TD3): the agent proposes ``clip(a^b + q_residual * mu(s))``, a residual that starts at zero; ``None``: its own action."""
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
    save_model: bool = False
    """Keep the final model in the results directory (only where a notebook needs it)."""
    description: str = ""
    """One line for tables and figure legends."""

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name and all(c.isalnum() or c in "-_" for c in self.name)):
            _fail("name", "a non-empty string of letters, digits, '-' and '_'", self.name)
        if self.switch not in SWITCH_TYPES:
            _fail("switch", f"one of {SWITCH_TYPES}", self.switch)
        if self.algo not in ALGOS:
            _fail("algo", f"one of {ALGOS}", self.algo)
        if self.switch == "q" and self.algo not in OFF_POLICY:
            _fail("algo", f"one of {OFF_POLICY} for switch='q'", self.algo)
        self._resolve_preset()
        task = tasks.get(self.task)
        object.__setattr__(self, "task_options", task.options(self.task_options, where="ExperimentConfig.task_options"))
        if not (_is_num(self.lam) and self.lam >= 0):
            _fail("lam", "a number >= 0", self.lam)
        if not (_is_num(self.eta) and 0 <= self.eta <= 1):
            _fail("eta", "a number in [0, 1]", self.eta)
        if self.decision_rule not in DECISION_RULES:
            _fail("decision_rule", f"one of {DECISION_RULES}", self.decision_rule)
        if self.decision_map not in DECISION_MAPS:
            _fail("decision_map", f"one of {DECISION_MAPS}", self.decision_map)
        if self.decision_noise is not None and not (_is_num(self.decision_noise) and self.decision_noise >= 0):
            _fail("decision_noise", "None or a number >= 0", self.decision_noise)
        if self.decision_gradient not in DECISION_GRADIENTS:
            _fail("decision_gradient", f"one of {DECISION_GRADIENTS}", self.decision_gradient)
        if self.decision_gradient != "plain" and self.algo not in ("ddpg", "td3"):
            _fail("decision_gradient", "'plain' unless algo is ddpg or td3 (a deterministic tanh actor)", self.decision_gradient)
        if self.decision_init not in DECISION_INITS:
            _fail("decision_init", f"one of {DECISION_INITS}", self.decision_init)
        if self.decision_init == "baseline" and self.decision_gradient != "inverting_linear":
            _fail("decision_init", "'random' unless decision_gradient='inverting_linear' (the decision entry without tanh)", self.decision_init)
        agent_only_fields = {
            "decision_rule": "threshold",
            "decision_map": "linear",
            "decision_noise": None,
            "decision_gradient": "plain",
            "decision_init": "random",
        }
        for name, default in agent_only_fields.items():
            if self.switch != "agent" and getattr(self, name) != default:
                _fail(name, f"{default!r} unless switch='agent'", getattr(self, name))
        if self.decision_noise is not None and self.algo not in ("ddpg", "td3"):
            _fail("decision_noise", "None unless algo is ddpg or td3 (the algorithms with action noise)", self.decision_noise)
        if not isinstance(self.t_train, dict):
            _fail("t_train", "a mapping with keys dist, low, high, p", self.t_train)
        unknown = set(self.t_train) - {f.name for f in dataclasses.fields(TTrain)}
        if unknown:
            _fail("t_train", f"a mapping with keys among dist, low, high, p (unknown: {sorted(unknown)})", self.t_train)
        try:
            TTrain(**self.t_train)
        except ValueError as exc:
            raise ValueError(f"ExperimentConfig.{exc}") from None
        object.__setattr__(self, "net_arch", tuple(self.net_arch) if isinstance(self.net_arch, (list, tuple)) else self.net_arch)
        if not (isinstance(self.net_arch, tuple) and self.net_arch and all(_is_int(n) and n >= 1 for n in self.net_arch)):
            _fail("net_arch", "a non-empty list of integers >= 1", self.net_arch)
        for name in ("total_steps", "eval_every", "test_episodes", "batch_size", "buffer_size"):
            value = getattr(self, name)
            if not (_is_int(value) and value >= 1):
                _fail(name, "an integer >= 1", value)
        if not (_is_int(self.learning_starts) and self.learning_starts >= 0):
            _fail("learning_starts", "an integer >= 0", self.learning_starts)
        if not (_is_int(self.train_freq) and self.train_freq >= 1):
            _fail("train_freq", "an integer >= 1", self.train_freq)
        if self.train_freq_unit not in ("step", "episode"):
            _fail("train_freq_unit", "'step' or 'episode'", self.train_freq_unit)
        if not (_is_int(self.gradient_steps) and (self.gradient_steps >= 1 or self.gradient_steps == -1)):
            _fail("gradient_steps", "an integer >= 1, or -1", self.gradient_steps)
        if not (_is_int(self.test_seed_offset) and self.test_seed_offset >= 1_000_000):
            _fail("test_seed_offset", "an integer >= 1000000 (training seeds stay below)", self.test_seed_offset)
        object.__setattr__(self, "seeds", tuple(self.seeds) if isinstance(self.seeds, (list, tuple)) else self.seeds)
        if not (
            isinstance(self.seeds, tuple)
            and self.seeds
            and all(_is_int(s) and 0 <= s < 1_000_000 for s in self.seeds)
            and len(set(self.seeds)) == len(self.seeds)
        ):
            _fail("seeds", "a non-empty list of distinct integers in [0, 999999]", self.seeds)
        if self.n_critics is not None and not (_is_int(self.n_critics) and self.n_critics >= 1 and self.algo in OFF_POLICY):
            _fail("n_critics", f"None or an integer >= 1 (with algo in {OFF_POLICY})", self.n_critics)
        if not (_is_num(self.q_margin) and self.q_margin >= 0):
            _fail("q_margin", "a number >= 0", self.q_margin)
        if self.q_bootstrap not in BOOTSTRAPS:
            _fail("q_bootstrap", f"one of {BOOTSTRAPS}", self.q_bootstrap)
        if self.q_reduction not in REDUCTIONS:
            _fail("q_reduction", f"one of {REDUCTIONS}", self.q_reduction)
        if self.q_critic not in DECISION_CRITICS:
            _fail("q_critic", f"one of {DECISION_CRITICS}", self.q_critic)
        if not (_is_num(self.q_k) and self.q_k >= 0):
            _fail("q_k", "a number >= 0", self.q_k)
        if self.q_k != 1.0 and self.q_reduction != "lcb":
            _fail("q_k", "1.0 (its default) unless q_reduction='lcb'", self.q_k)
        # the do-no-harm candidates' settings: off (None), or a positive number on the Q switch they belong to
        for name, algos in (("q_bc", ("ddpg", "td3")), ("q_residual", ("ddpg", "td3")), ("q_calibrated", OFF_POLICY)):
            value = getattr(self, name)
            if value is not None and not (_is_num(value) and value > 0):
                _fail(name, "None or a number > 0", value)
            if value is not None and (self.switch != "q" or self.algo not in algos):
                _fail(name, f"None unless switch='q' with algo in {algos}", value)
        if self.q_floor is not None and not (_is_num(self.q_floor) and self.switch == "q" and self.algo in OFF_POLICY):
            _fail("q_floor", f"None, or a finite number with switch='q' and algo in {OFF_POLICY}", self.q_floor)
        if self.q_floor_error not in ERROR_MEASURES or (self.q_floor_error != "step" and self.q_floor is None):
            _fail("q_floor_error", f"one of {ERROR_MEASURES}, and 'step' unless q_floor is set", self.q_floor_error)
        if not (_is_num(self.learning_rate) and self.learning_rate > 0):
            _fail("learning_rate", "a number > 0", self.learning_rate)
        if not (_is_num(self.gamma) and 0 < self.gamma <= 1):
            _fail("gamma", "a number in (0, 1]", self.gamma)
        if not (_is_num(self.tau) and 0 < self.tau <= 1):
            _fail("tau", "a number in (0, 1]", self.tau)
        if not (_is_num(self.action_noise) and self.action_noise >= 0):
            _fail("action_noise", "a number >= 0", self.action_noise)
        if self.peer is not None:
            if self.peer not in PEERS:
                _fail("peer", f"None or one of {PEERS}", self.peer)
            if self.switch != "none":
                _fail("peer", "None unless switch='none' (a peer replaces the switch)", self.peer)
            if self.peer.startswith("jsrl") and self.algo not in ("ddpg", "td3"):
                _fail("algo", "'ddpg' or 'td3' for the jump-start peers (JumpStartDDPG, JumpStartTD3)", self.algo)
        if not (_is_int(self.jsrl_max_horizon) and self.jsrl_max_horizon >= 1):
            _fail("jsrl_max_horizon", "an integer >= 1", self.jsrl_max_horizon)
        if not (_is_int(self.jsrl_stages) and self.jsrl_stages >= 1):
            _fail("jsrl_stages", "an integer >= 1", self.jsrl_stages)
        if not (_is_num(self.jsrl_tolerance) and 0 <= self.jsrl_tolerance <= 1):
            _fail("jsrl_tolerance", "a number in [0, 1]", self.jsrl_tolerance)
        if not (_is_num(self.residual_scale) and self.residual_scale > 0):
            _fail("residual_scale", "a number > 0", self.residual_scale)
        if self.residual_init not in RESIDUAL_INITS:
            _fail("residual_init", f"one of {RESIDUAL_INITS}", self.residual_init)
        if self.residual_init != "zero" and self.peer != "residual":
            _fail("residual_init", "'zero' (its default) unless peer='residual'", self.residual_init)
        if self.peer == "residual" and self.residual_init == "zero" and self.algo not in ("ddpg", "td3"):
            _fail("residual_init", "'default' unless algo is 'ddpg' or 'td3' (zero starts a deterministic actor)", self.residual_init)
        if self.warmup not in Q_WARMUPS:
            _fail("warmup", f"one of {Q_WARMUPS}", self.warmup)
        if self.warmup == "learned" and self.switch != "q":
            _fail("warmup", "'switch' or 'baseline' unless switch='q' ('learned' waits for the Q switch's first update)", self.warmup)
        if self.warmup == "baseline" and not (self.switch in ("q", "agent") and self.algo in ("ddpg", "td3")):
            _fail("warmup", "'switch' unless switch is 'q' or 'agent' with algo 'ddpg' or 'td3'", self.warmup)
        if not isinstance(self.store_prefix, bool) or (self.store_prefix and self.switch not in ("q", "agent")):
            _fail("store_prefix", "true or false (true only with switch='q' or 'agent')", self.store_prefix)
        if self.store_prefix and self.switch == "agent" and self.algo not in OFF_POLICY:
            _fail("store_prefix", f"false unless algo is one of {OFF_POLICY} (a replay buffer)", self.store_prefix)
        self._check_what_applies()
        if not isinstance(self.obs_rescale, bool):
            _fail("obs_rescale", "true or false", self.obs_rescale)
        if not isinstance(self.save_model, bool):
            _fail("save_model", "true or false", self.save_model)

    def _check_what_applies(self) -> None:
        """A setting of a switch that this config does not run is an error that names it, not a silent no-op: each
        group's fields may leave their defaults only where the group applies (:data:`FIELD_GROUPS`)."""
        defaults = {f.name: f.default for f in dataclasses.fields(self)}
        for group, (applies, fields) in FIELD_GROUPS.items():
            if applies(self):
                continue
            for name in fields:
                if getattr(self, name) != defaults[name]:
                    _fail(name, f"{defaults[name]!r} (its default) unless {group}", getattr(self, name))

    def _resolve_preset(self) -> None:
        """Fill the switch's fields still at their defaults from the library's preset (the one source of the presets)."""
        if self.preset is None:
            return
        if self.preset not in PRESETS:
            _fail("preset", f"None or one of {PRESETS}", self.preset)
        defaults = {f.name: f.default for f in dataclasses.fields(self)}
        if self.switch == "q":
            settings = {k: v for k, v in Q_SWITCH_PRESETS[self.preset].items()}
        elif self.switch == "agent" and self.algo in ("ddpg", "td3"):
            settings = dict(AGENT_DECISION_PRESETS[self.preset])
            if self.algo == "td3":
                settings.pop("n_critics")  # TD3 keeps its own twin critics, as AgentDecisionTD3 does
        else:
            _fail("preset", "None unless switch is 'q', or 'agent' with algo 'ddpg' or 'td3' (the learners with presets)", self.preset)
        for name, value in settings.items():
            if getattr(self, name) == defaults[name] and value is not None:
                object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ helpers
    @property
    def t_train_dist(self) -> TTrain:
        """The prefix: the config's ``t_train``, or the jump-start guide's horizon for the JSRL peers
        (random: U{0..H}; curriculum: H, then shortened by its callback)."""
        if self.peer == "jsrl_random":
            return TTrain("uniform", 0, self.jsrl_max_horizon)
        if self.peer == "jsrl_curriculum":
            return TTrain("uniform", self.jsrl_max_horizon, self.jsrl_max_horizon)
        return TTrain(**self.t_train)

    @property
    def q_rule(self) -> QSwitchRule:
        return QSwitchRule(
            margin=float(self.q_margin), bootstrap=self.q_bootstrap, reduction=self.q_reduction, critic=self.q_critic, k=float(self.q_k)
        )

    @property
    def task_spec(self) -> "tasks.Task":
        return tasks.get(self.task)

    def option(self, name: str) -> Any:
        """One task option (``config.option("epsilon")``), with an error naming the task's options."""
        if name not in self.task_options:
            raise KeyError(f"task {self.task!r} has no option {name!r}; known: {sorted(self.task_options)}")
        return self.task_options[name]

    def replace(self, **changes: Any) -> "ExperimentConfig":
        """A copy with some fields changed (validated again). Unknown fields raise ``ValueError``.

        ``task_options`` are merged into the current ones, so ``replace(task_options={"epsilon": 0.2})`` keeps
        the other options; a change of ``task`` starts from the new task's defaults."""
        changes = _legacy_to_task_options(changes, self.task_options if changes.get("task", self.task) == self.task else {})
        known = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - known
        if unknown:
            raise ValueError(f"unknown ExperimentConfig field(s) {sorted(unknown)}; known: {sorted(known)}")
        if changes.get("task", self.task) != self.task:
            changes.setdefault("task_options", {})
        elif "task_options" in changes and isinstance(changes["task_options"], dict):
            changes["task_options"] = {**self.task_options, **changes["task_options"]}
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["net_arch"] = list(self.net_arch)
        d["seeds"] = list(self.seeds)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ExperimentConfig":
        """From :meth:`to_dict`, or from the ``meta.json`` of a run made before tasks existed (``reward``,
        ``epsilon`` and ``env_kwargs`` fields: the reach-avoid task's options)."""
        data = _legacy_to_task_options(dict(data), {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown ExperimentConfig field(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)


LEGACY_REACH_AVOID_FIELDS = ("reward", "epsilon", "env_kwargs")
"""Fields of configs made before tasks existed: reach-avoid options now (``env_kwargs`` held the rest)."""


def _legacy_to_task_options(data: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
    """``reward=``, ``epsilon=`` and ``env_kwargs=`` of the reach-avoid configs made before tasks existed, as
    ``task_options`` over ``base``; anything else passes through."""
    legacy = [k for k in LEGACY_REACH_AVOID_FIELDS if k in data]
    if not legacy:
        return data
    if data.get("task", tasks.DEFAULT_TASK) != "reach_avoid":
        raise ValueError(f"ExperimentConfig: {legacy} are reach-avoid options; pass them in task_options for task {data.get('task')!r}")
    data = dict(data)
    options = {**base, **dict(data.get("task_options") or {})}
    extra = data.pop("env_kwargs", None) or {}
    if not isinstance(extra, dict):
        _fail("env_kwargs", "a mapping", extra)
    options.update(extra)
    for key in ("reward", "epsilon"):
        if key in data:
            options[key] = data.pop(key)
    data["task_options"] = options
    return data


def field_docs() -> dict[str, str]:
    """Field name -> docstring, read from this module's source (for ``--help`` and the docs)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(ExperimentConfig))
    docs: dict[str, str] = {}
    body = tree.body[0].body  # type: ignore[attr-defined]
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(getattr(nxt, "value", None), ast.Constant):
            docs[node.target.id] = str(nxt.value.value)  # type: ignore[attr-defined]
    return docs
