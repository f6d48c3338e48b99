"""``ExperimentConfig``: one validated description of a training run (any seed)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Optional

from shadowrl import tasks
from shadowrl.experiments.settings import (
    FLAT,
    FLAT_DEFAULTS,
    GROUPS,
    AgentSwitchSettings,
    PeerSettings,
    QSwitchSettings,
    SB3Settings,
    fail,
    flatten,
    is_int,
)
from shadowrl.shadow.agent_decision import AGENT_DECISION_PRESETS, PRESETS
from shadowrl.shadow.prefix import TTrain
from shadowrl.shadow.q_switch import Q_SWITCH_PRESETS, Q_WARMUPS, QSwitchRule
from shadowrl.shadow.wrap import SWITCH_TYPES

ALGOS = ("ddpg", "td3", "sac", "ppo")
GATES = ("episode", "risk", "episode_risk", "evidence")
"""The earned-control mechanisms a config can name (issue 49): the gate, the handover, both, and the handover at every
state (``evidence``), as candidates A-E use them (decisions 0037 and 0044)."""
OFF_POLICY = ("ddpg", "td3", "sac")
DETERMINISTIC = ("ddpg", "td3")
"""The algorithms with a deterministic tanh actor and action noise."""

GROUP_RUNS: dict[str, str] = {
    "q": "switch='q'",
    "agent": "switch='agent'",
    "peer": "a peer is set (peer: jsrl_curriculum, jsrl_random or residual)",
}
"""Where each switch's (or the peer's) group runs (:func:`group_runs`); the config holds it there only, ``None`` elsewhere."""


@dataclass(frozen=True)
class ExperimentConfig:
    """A training run on one task, minus the seed. Validated on construction.

    SB3's own arguments are one group (``sb3``); a switch's settings are the group of that switch (``q``, ``agent``)
    and a peer's are ``peer``, each held only where it runs, so a setting that does not apply cannot be set. Profiles,
    ``meta.json`` and the hash use the flat names (``q_margin``, ``lam``, ``learning_rate``): :meth:`from_dict`,
    :meth:`replace` and :meth:`to_dict` read and write them (:data:`shadowrl.experiments.settings.FLAT`).
    """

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
    """Shadow arms: ``default`` or ``paper`` fills the switch's settings not set by hand (``explicit``) from the library's own
    presets (``Q_SWITCH_PRESETS``, ``AGENT_DECISION_PRESETS``), so a run trains the learner ``ShadowDDPG(preset=...)`` or
    ``AgentDecisionDDPG(preset=...)`` builds; resolved into those settings before hashing. ``None``: the settings as given."""
    algo: str = "ddpg"
    """SB3 algorithm: ``ddpg``, ``td3``, ``sac`` (any switch) or ``ppo`` (``none``/``agent`` only)."""
    t_train: dict = field(default_factory=lambda: {"dist": "uniform", "low": 0, "high": 20})
    """Prefix length distribution, keys of :class:`shadowrl.TTrain` (dist, low, high, p)."""
    warmup: str = "switch"
    """Shadow arms (DDPG/TD3): who acts during the ``learning_starts`` random warm-up: ``switch`` (the switch decides,
    as on any step, and an untrained one hands the system random actions), ``baseline`` (π^b acts) or, for the Q switch,
    ``learned`` (π^b acts until the learner's first update too)."""
    gate: Optional[str] = None
    """Shadow arms (DDPG/TD3/SAC Q switch; DDPG/TD3 agent decision): ``episode``, the conservative episode gate
    (:mod:`shadowrl.shadow.earned`: π^b flies whole episodes until the learner has earned control from returns and
    failures actually flown; the task's failure signal feeds its failure budget); ``risk``, the risk-triggered handover
    (:mod:`shadowrl.shadow.risk`: π^b flies until an ensemble trained on its own flights says it is about to fail);
    ``episode_risk``, both; ``evidence``, the handover at every state once π^b's own flights hold enough failures
    (``RiskHandover(every_state=True)``, decision 0044); ``None``: none, as every run before issue 49."""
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
    save_model: bool = False
    """Keep the final model in the results directory (only where a notebook needs it)."""
    description: str = ""
    """One line for tables and figure legends."""
    sb3: SB3Settings = field(default_factory=SB3Settings)
    """SB3's keyword arguments (:class:`~shadowrl.experiments.settings.SB3Settings`), passed through."""
    q: Optional[QSwitchSettings] = None
    """The Q switch's settings (:class:`~shadowrl.experiments.settings.QSwitchSettings`); filled with its defaults
    where ``switch="q"``, and ``None`` elsewhere."""
    agent: Optional[AgentSwitchSettings] = None
    """The agent switch's settings (:class:`~shadowrl.experiments.settings.AgentSwitchSettings`); filled with its
    defaults where ``switch="agent"``, and ``None`` elsewhere."""
    peer: Optional[PeerSettings] = None
    """A peer of shadow mode instead of the switch (``switch="none"``), :class:`~shadowrl.experiments.settings.PeerSettings`;
    ``None``: no peer."""
    explicit: Optional[frozenset] = field(default=None, compare=False, repr=False)
    """The flat names set by hand, which a preset never overrides; ``None``: those whose values differ from their
    defaults (all a config built from groups can tell). :meth:`from_dict` and :meth:`replace` pass the names they were
    given. Not a setting: it is neither hashed nor stored."""

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name and all(c.isalnum() or c in "-_" for c in self.name)):
            fail("name", "a non-empty string of letters, digits, '-' and '_'", self.name)
        if self.switch not in SWITCH_TYPES:
            fail("switch", f"one of {SWITCH_TYPES}", self.switch)
        if self.algo not in ALGOS:
            fail("algo", f"one of {ALGOS}", self.algo)
        if self.switch == "q" and self.algo not in OFF_POLICY:
            fail("algo", f"one of {OFF_POLICY} for switch='q'", self.algo)
        for group, cls in GROUPS.items():
            value = getattr(self, group)
            if value is not None and not isinstance(value, cls):
                fail(group, f"None or a {cls.__name__}", value)
        for group in ("q", "agent"):  # a peer's group runs wherever it is set; _check_algo holds it to switch='none'
            if getattr(self, group) is not None and not group_runs(group, self.switch, self.peer_kind):
                fail(group, f"None unless {GROUP_RUNS[group]} (the settings of what this config does not run)", getattr(self, group))
        if self.switch == "q" and self.q is None:
            object.__setattr__(self, "q", QSwitchSettings())
        if self.switch == "agent" and self.agent is None:
            object.__setattr__(self, "agent", AgentSwitchSettings())
        if self.explicit is None:
            given = {flat: value for group in GROUPS for flat, value in flatten(group, getattr(self, group)).items()}
            object.__setattr__(self, "explicit", frozenset(f for f, v in given.items() if not is_default(v, FLAT_DEFAULTS[f])))
        else:
            object.__setattr__(self, "explicit", frozenset(self.explicit))
        self._resolve_preset()
        task = tasks.get(self.task)
        object.__setattr__(self, "task_options", task.options(self.task_options, where="ExperimentConfig.task_options"))
        self._check_algo()
        if not isinstance(self.t_train, dict):
            fail("t_train", "a mapping with keys dist, low, high, p", self.t_train)
        unknown = set(self.t_train) - {f.name for f in dataclasses.fields(TTrain)}
        if unknown:
            fail("t_train", f"a mapping with keys among dist, low, high, p (unknown: {sorted(unknown)})", self.t_train)
        try:
            TTrain(**self.t_train)
        except ValueError as exc:
            raise ValueError(f"ExperimentConfig.{exc}") from None
        object.__setattr__(self, "net_arch", tuple(self.net_arch) if isinstance(self.net_arch, (list, tuple)) else self.net_arch)
        if not (isinstance(self.net_arch, tuple) and self.net_arch and all(is_int(n) and n >= 1 for n in self.net_arch)):
            fail("net_arch", "a non-empty list of integers >= 1", self.net_arch)
        for name in ("total_steps", "eval_every", "test_episodes"):
            value = getattr(self, name)
            if not (is_int(value) and value >= 1):
                fail(name, "an integer >= 1", value)
        if not (is_int(self.test_seed_offset) and self.test_seed_offset >= 1_000_000):
            fail("test_seed_offset", "an integer >= 1000000 (training seeds stay below)", self.test_seed_offset)
        object.__setattr__(self, "seeds", tuple(self.seeds) if isinstance(self.seeds, (list, tuple)) else self.seeds)
        if not (
            isinstance(self.seeds, tuple)
            and self.seeds
            and all(is_int(s) and 0 <= s < 1_000_000 for s in self.seeds)
            and len(set(self.seeds)) == len(self.seeds)
        ):
            fail("seeds", "a non-empty list of distinct integers in [0, 999999]", self.seeds)
        if self.warmup not in Q_WARMUPS:
            fail("warmup", f"one of {Q_WARMUPS}", self.warmup)
        if self.warmup == "learned" and self.switch != "q":
            fail("warmup", "'switch' or 'baseline' unless switch='q' ('learned' waits for the Q switch's first update)", self.warmup)
        if self.warmup == "baseline" and not (self.switch in ("q", "agent") and self.algo in DETERMINISTIC):
            fail("warmup", "'switch' unless switch is 'q' or 'agent' with algo 'ddpg' or 'td3'", self.warmup)
        if self.gate is not None and not (self.gate in GATES and (self.switch == "q" or (self.switch == "agent" and self.algo in DETERMINISTIC))):
            fail("gate", f"None, or one of {GATES} with switch='q', or switch='agent' with algo 'ddpg' or 'td3'", self.gate)
        if not isinstance(self.store_prefix, bool) or (self.store_prefix and self.switch not in ("q", "agent")):
            fail("store_prefix", "true or false (true only with switch='q' or 'agent')", self.store_prefix)
        if self.store_prefix and self.switch == "agent" and self.algo not in OFF_POLICY:
            fail("store_prefix", f"false unless algo is one of {OFF_POLICY} (a replay buffer)", self.store_prefix)
        if not isinstance(self.obs_rescale, bool):
            fail("obs_rescale", "true or false", self.obs_rescale)
        if not isinstance(self.save_model, bool):
            fail("save_model", "true or false", self.save_model)

    def _check_algo(self) -> None:
        """The settings that hold only with some algorithms (each group checks its own values)."""
        if self.sb3.n_critics is not None and self.algo not in OFF_POLICY:
            fail("n_critics", f"None unless algo is one of {OFF_POLICY}", self.sb3.n_critics)
        if self.agent is not None and self.agent.decision_gradient != "plain" and self.algo not in DETERMINISTIC:
            fail("decision_gradient", "'plain' unless algo is ddpg or td3 (a deterministic tanh actor)", self.agent.decision_gradient)
        if self.agent is not None and self.agent.decision_noise is not None and self.algo not in DETERMINISTIC:
            fail("decision_noise", "None unless algo is ddpg or td3 (the algorithms with action noise)", self.agent.decision_noise)
        if self.q is not None:
            for name in ("bc", "residual"):
                if getattr(self.q, name) is not None and self.algo not in DETERMINISTIC:
                    fail(f"q_{name}", f"None unless switch='q' with algo in {DETERMINISTIC}", getattr(self.q, name))
        if self.peer is not None:
            if self.switch != "none":
                fail("peer", "None unless switch='none' (a peer replaces the switch)", self.peer.kind)
            if self.peer.jump_start and self.algo not in DETERMINISTIC:
                fail("algo", "'ddpg' or 'td3' for the jump-start peers (JumpStartDDPG, JumpStartTD3)", self.algo)
            if self.peer.kind == "residual" and self.peer.residual_init == "zero" and self.algo not in DETERMINISTIC:
                fail("residual_init", "'default' unless algo is 'ddpg' or 'td3' (zero starts a deterministic actor)", self.peer.residual_init)

    def _resolve_preset(self) -> None:
        """Fill the switch's settings not set by hand (``explicit``) from the library's preset (the one source of the
        presets): a value set by hand wins, even where it equals the setting's default, as in the library's classes."""
        if self.preset is None:
            return
        if self.preset not in PRESETS:
            fail("preset", f"None or one of {PRESETS}", self.preset)
        if self.switch == "q":
            settings = dict(Q_SWITCH_PRESETS[self.preset])
        elif self.switch == "agent" and self.algo in DETERMINISTIC:
            settings = dict(AGENT_DECISION_PRESETS[self.preset])
            if self.algo == "td3":
                settings.pop("n_critics")  # TD3 keeps its own twin critics, as AgentDecisionTD3 does
        else:
            fail("preset", "None unless switch is 'q', or 'agent' with algo 'ddpg' or 'td3' (the learners with presets)", self.preset)
        # the gate stays the config's own field: a preset resolves the switch's rule only, so the shipped runs that name
        # a preset keep their hashes (docs/using.md's defaults table: the learners' presets also set the gate)
        settings.pop("gate", None)
        for flat, value in settings.items():
            group, name = FLAT[flat]
            current = getattr(self, group)
            if flat not in self.explicit and value is not None:
                object.__setattr__(self, group, dataclasses.replace(current, **{name: value}))

    # ------------------------------------------------------------------ helpers
    @property
    def t_train_dist(self) -> TTrain:
        """The prefix: the config's ``t_train``, or the jump-start guide's horizon for the JSRL peers
        (random: U{0..H}; curriculum: H, then shortened by its callback)."""
        if self.peer is not None and self.peer.kind == "jsrl_random":
            return TTrain("uniform", 0, self.peer.jsrl_max_horizon)
        if self.peer is not None and self.peer.kind == "jsrl_curriculum":
            return TTrain("uniform", self.peer.jsrl_max_horizon, self.peer.jsrl_max_horizon)
        return TTrain(**self.t_train)

    @property
    def q_rule(self) -> QSwitchRule:
        """The Q switch's rule (the paper's plain rule where the config runs no Q switch)."""
        return self.q.rule if self.q is not None else QSwitchRule()

    @property
    def peer_kind(self) -> Optional[str]:
        return None if self.peer is None else self.peer.kind

    def decision_options(self) -> dict[str, Any]:
        """What a deployed policy needs of the agent switch (``eta``, ``decision_map``); none for the other switches."""
        return {} if self.agent is None else {"eta": self.agent.eta, "decision_map": self.agent.decision_map}

    @property
    def task_spec(self) -> "tasks.Task":
        return tasks.get(self.task)

    def option(self, name: str) -> Any:
        """One task option (``config.option("epsilon")``), with an error naming the task's options."""
        if name not in self.task_options:
            raise KeyError(f"task {self.task!r} has no option {name!r}; known: {sorted(self.task_options)}")
        return self.task_options[name]

    def replace(self, **changes: Any) -> "ExperimentConfig":
        """A copy with some settings changed, by their flat names (``q_margin=3``) or as whole groups (``q=...``),
        validated again. Unknown names raise ``ValueError``.

        ``task_options`` are merged into the current ones, so ``replace(task_options={"epsilon": 0.2})`` keeps
        the other options; a change of ``task`` starts from the new task's defaults."""
        changes = _legacy_to_task_options(changes, self.task_options if changes.get("task", self.task) == self.task else {})
        unknown = set(changes) - set(FLAT) - TOP_LEVEL - set(GROUPS)
        if unknown:
            raise ValueError(f"unknown ExperimentConfig field(s) {sorted(unknown)}; known: {sorted(TOP_LEVEL | set(FLAT))}")
        if changes.get("task", self.task) != self.task:
            changes.setdefault("task_options", {})
        elif "task_options" in changes and isinstance(changes["task_options"], dict):
            changes["task_options"] = {**self.task_options, **changes["task_options"]}
        data = {name: value for name, value in self.to_dict().items() if name in TOP_LEVEL or name in self.explicit}
        explicit = set(self.explicit)
        for group in [g for g in changes if g in GROUPS]:
            flat = _flat_group(group, changes.pop(group))
            explicit -= set(flat)  # a whole group replaces its settings: those at their defaults are the preset's to fill
            data.update({f: v for f, v in flat.items() if not is_default(v, FLAT_DEFAULTS[f])})
        return ExperimentConfig.from_dict({**data, **changes}, explicit=explicit | (set(changes) & set(FLAT)) | (set(data) & set(FLAT)))

    def to_dict(self) -> dict[str, Any]:
        """The flat form: every setting by its flat name (a group that does not run gives its defaults), as
        ``meta.json`` stores it and the hash reads it."""
        flat: dict[str, Any] = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in GROUPS}
        for group in GROUPS:
            flat.update(flatten(group, getattr(self, group)))
        flat["net_arch"] = list(self.net_arch)
        flat["seeds"] = list(self.seeds)
        flat["task_options"] = dict(self.task_options)
        flat["t_train"] = dict(self.t_train)
        return {name: flat[name] for name in FLAT_ORDER}

    @classmethod
    def from_dict(cls, data: dict[str, Any], explicit: Optional[set] = None) -> "ExperimentConfig":
        """From the flat form (:meth:`to_dict`, a profile's YAML), or from the ``meta.json`` of a run made before tasks
        existed (``reward``, ``epsilon`` and ``env_kwargs`` fields: the reach-avoid task's options).

        A group's setting left at its default is dropped where the group does not run (the flat form lists them all);
        one set to anything else there is an error that names it. Every setting named in ``data`` is set by hand
        (``explicit``), so a preset fills only the names ``data`` leaves out."""
        data = _legacy_to_task_options(dict(data), {})
        unknown = set(data) - set(FLAT) - TOP_LEVEL
        if unknown:
            raise ValueError(f"unknown ExperimentConfig field(s) {sorted(unknown)}; known: {sorted(TOP_LEVEL | set(FLAT))}")
        top = {k: v for k, v in data.items() if k in TOP_LEVEL}
        switch, peer = top.get("switch", DEFAULT_SWITCH), data.get("peer")
        values: dict[str, dict[str, Any]] = {g: {} for g in GROUPS}
        for flat in sorted(set(data) & set(FLAT), key=FLAT_ORDER.index):
            group, name = FLAT[flat]
            if group_runs(group, switch, peer):
                values[group][name] = data[flat]
            elif not is_default(data[flat], FLAT_DEFAULTS[flat]):
                fail(flat, f"{FLAT_DEFAULTS[flat]!r} (its default) unless {GROUP_RUNS[group]}", data[flat])
        named = set(data) & set(FLAT) if explicit is None else set(explicit)
        return cls(**top, **{g: GROUPS[g](**v) for g, v in values.items() if group_runs(g, switch, peer)}, explicit=frozenset(named))


TOP_LEVEL = frozenset(f.name for f in dataclasses.fields(ExperimentConfig) if f.name not in GROUPS and f.name != "explicit")
"""The settings of every config, outside the groups."""

FLAT_ORDER = (
    "name",
    "task",
    "task_options",
    "switch",
    "preset",
    "algo",
    "lam",
    "eta",
    "decision_rule",
    "decision_map",
    "decision_gradient",
    "decision_noise",
    "decision_init",
    "t_train",
    "peer",
    "jsrl_max_horizon",
    "jsrl_stages",
    "jsrl_tolerance",
    "residual_scale",
    "residual_init",
    "warmup",
    "gate",
    "store_prefix",
    "net_arch",
    "obs_rescale",
    "total_steps",
    "eval_every",
    "test_episodes",
    "test_seed_offset",
    "seeds",
    "n_critics",
    "q_margin",
    "q_bootstrap",
    "q_reduction",
    "q_critic",
    "q_k",
    "q_bc",
    "q_calibrated",
    "q_floor",
    "q_floor_error",
    "q_residual",
    "learning_rate",
    "batch_size",
    "buffer_size",
    "learning_starts",
    "train_freq",
    "train_freq_unit",
    "gradient_steps",
    "gamma",
    "tau",
    "action_noise",
    "save_model",
    "description",
)
"""The flat form's order, the order of the fields before they were grouped (``show`` prints it)."""


DEFAULT_SWITCH = next(f.default for f in dataclasses.fields(ExperimentConfig) if f.name == "switch")


def group_runs(group: str, switch: str, peer: Optional[str]) -> bool:
    """Whether a config with this ``switch`` and ``peer`` holds ``group`` (SB3's always)."""
    return {"sb3": True, "q": switch == "q", "agent": switch == "agent", "peer": peer is not None}[group]


def applies(flat: str, switch: str, peer: Optional[str]) -> bool:
    """Whether the setting of this flat name applies to a config with this ``switch`` and ``peer``."""
    return flat not in FLAT or group_runs(FLAT[flat][0], switch, peer)


def is_default(value: Any, default: Any) -> bool:
    """``value`` is the setting's default (0 and 0.0 alike, a bool never a number)."""
    return value == default and isinstance(value, bool) == isinstance(default, bool)


def _flat_group(group: str, settings: Any) -> dict[str, Any]:
    """A group passed to :meth:`ExperimentConfig.replace`, as flat names."""
    if settings is not None and not isinstance(settings, GROUPS[group]):
        fail(group, f"None or a {GROUPS[group].__name__}", settings)
    return flatten(group, settings)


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
        fail("env_kwargs", "a mapping", extra)
    options.update(extra)
    for key in ("reward", "epsilon"):
        if key in data:
            options[key] = data.pop(key)
    data["task_options"] = options
    return data


def field_docs() -> dict[str, str]:
    """Flat name -> docstring, read from the sources of the config and its groups (for ``--help`` and the docs)."""
    import ast
    import inspect

    from shadowrl.experiments import settings

    def attribute_docs(cls: type) -> dict[str, str]:
        body = ast.parse(inspect.getsource(cls)).body[0].body  # type: ignore[attr-defined]
        return {
            node.target.id: str(nxt.value.value)  # type: ignore[attr-defined]
            for node, nxt in zip(body, body[1:])
            if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(getattr(nxt, "value", None), ast.Constant)
        }

    docs = {k: v for k, v in attribute_docs(ExperimentConfig).items() if k not in GROUPS}
    for flat, (group, name) in settings.FLAT.items():
        docs[flat] = attribute_docs(GROUPS[group])[name]
    return {name: docs[name] for name in FLAT_ORDER}
