"""Control earned from returns actually flown: a conservative episode gate over any per-step switch.

Shadow mode's switches decide from the critics' comparison, and a buffer of π^b's own flights holds no failure to warn
a critic (decision 0031 (docs/decisions/0031-do-no-harm-by-design.md)). The gate decides *who flies the next whole episode* from the
returns and failures of episodes actually flown, with no critic: π^b alone, or π^c (the learner's per-step switch,
frozen as a snapshot). It is the conservative condition of conservative bandits and conservative exploration (Wu et al.
2016; Garcelon et al. 2020) with π^b's unknown value replaced by confidence bounds, and high-confidence policy
improvement's test (Thomas et al. 2015) for promotion and deployment. The rule and why each part is as it is:
decision 0037 (docs/decisions/0037-control-earned-from-returns.md).

The budget after k episodes, of which the set C was flown by π^c::

    B_k = sum_{i in C} (G_i - V_b_upper) - 2 * s_b * sqrt(|C|) + alpha * k * |V_b|_lower

(``s_b`` the spread of π^b's returns: harm is judged against π^b's returns from the same starts, not its mean). π^c may
fly the next episode only if ``B_{k+1} + (G_worst - V_b_upper) >= 0`` counting it (it may be the worst yet) and
its failures stay within ``c0`` plus what π^b's own failure rate explains; a snapshot whose flown episodes give a lower
bound on its mean return above ``V_b_upper`` is *promoted*, flies every episode the failure budget allows, and is what
``predict()`` deploys. Until a snapshot is promoted, ``predict()`` is π^b.
"""

from __future__ import annotations

import copy
import math
from contextlib import contextmanager
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, Callable, Iterator, Optional, Union

import numpy as np

BASELINE, LEARNER = "baseline", "learner"
MEASURED = "measured"
"""``EpisodeGate(worst_return="measured")``: the worst case is the lowest return flown so far (candidate A as run)."""
COUNTERFACTUAL_SPREADS = 2.0
"""How many standard deviations of π^b's own returns, summed over π^c's episodes, the budget keeps in reserve."""
FailureSignal = Union[str, Callable[[dict], bool], None]
"""How the gate reads a failure off the ``info`` of an episode's steps: an ``info`` key (the lander's ``"crashed"``), a
callable ``info -> bool``, or ``None`` (the system has no failure signal: returns only)."""


def failed(signal: FailureSignal, info: dict) -> bool:
    """Does this step's ``info`` say the system failed, by the failure signal (:data:`FailureSignal`)?"""
    if signal is None:
        return False
    return bool(signal(info)) if callable(signal) else bool(info.get(signal, False))


def check_handover(handover: Any) -> Any:
    """``None`` (no handover) or a :class:`~shadowrl.shadow.risk.RiskHandover` (copied, with no data)."""
    from shadowrl.shadow.risk import RISK_SETTINGS, RiskHandover

    if handover is None:
        return None
    if isinstance(handover, RiskHandover):
        return RiskHandover(**{k: getattr(handover, k) for k in RISK_SETTINGS})
    raise ValueError(f"handover must be None or a RiskHandover (shadowrl.shadow.risk), got {handover!r}")


def _finite(name: str, value: Any, low: float, high: float = math.inf, low_open: bool = False) -> float:
    ok = isinstance(value, (int, float, np.floating)) and not isinstance(value, bool) and math.isfinite(float(value))
    ok = ok and (float(value) > low if low_open else float(value) >= low) and float(value) <= high
    if not ok:
        bound = f"{'>' if low_open else '>='} {low}" + (f" and <= {high}" if high < math.inf else "")
        raise ValueError(f"EpisodeGate: {name} must be a finite number {bound}, got {value!r}")
    return float(value)


def _count(name: str, value: Any, low: int) -> int:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low):
        raise ValueError(f"EpisodeGate: {name} must be an integer >= {low}, got {value!r}")
    return int(value)


def t_quantile(p: float, dof: int) -> float:
    """Student's t quantile by the Cornish-Fisher expansion around the normal's (Abramowitz & Stegun 26.7.5), so the
    library needs no scipy: for 1 - delta up to 0.95, within 0.1 % of the exact value from 4 degrees of freedom on,
    which is where the gate reads it (a promotion needs 5 episodes); below that, and for smaller delta, it is too small.
    """
    z = NormalDist().inv_cdf(p)
    v = float(dof)
    return z + (z**3 + z) / (4 * v) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2) + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)


def mean_bounds(values: list[float], delta: float) -> tuple[float, float]:
    """One-sided (1 - delta) Student-t bounds on the mean of ``values``: (lower, upper); infinite with fewer than 2."""
    n = len(values)
    if n < 2:
        return -math.inf, math.inf
    mean, sd = float(np.mean(values)), float(np.std(values, ddof=1))
    width = t_quantile(1.0 - delta, n - 1) * sd / math.sqrt(n)
    return mean - width, mean + width


@dataclass
class EpisodeGate:
    """Who flies the next episode, from the returns and failures of the episodes flown so far.

    :param alpha: the return budget: the episodes flown may fall short of π^b's by at most ``alpha`` times π^b's value
    :param delta: each confidence bound holds with probability ``1 - delta``
    :param c0: excess failures over π^b's forgiven outright (beyond them, two Poisson standard deviations of π^b's own)
    :param refresh: π^c's snapshot is refreshed from the learner after this many episodes it flew
    :param min_baseline_episodes: π^b flies at least this many episodes before π^c's first (a bound needs a spread)
    :param min_promotion_episodes: a snapshot is promoted on no fewer of its own episodes than this
    :param worst_return: a proven lower bound on one episode's return, which the budget charges for π^c's next flight;
        ``None`` (the default): none is known, so no unproven π^c flies and π^b flies every episode (safe because it
        never acts); ``"measured"``: the lowest return flown so far (candidate A as run: not a bound, since π^c's first
        flight is the one least like anything flown)
    :param failure: how a step's ``info`` says the system failed (:data:`FailureSignal`); ``None``: no failure budget
    """

    alpha: float = 0.02
    delta: float = 0.05
    c0: int = 1
    refresh: int = 10
    min_baseline_episodes: int = 10
    min_promotion_episodes: int = 5
    worst_return: Union[float, str, None] = None
    failure: FailureSignal = None
    baseline_returns: list = field(default_factory=list)
    baseline_failures: int = 0
    learner_returns: list = field(default_factory=list)
    learner_failures: int = 0
    snapshot_returns: list = field(default_factory=list)
    promoted: bool = False
    lowest_return: float = math.inf

    def __post_init__(self) -> None:
        _finite("alpha", self.alpha, 0.0, 1.0)
        _finite("delta", self.delta, 0.0, 0.5, low_open=True)
        _count("c0", self.c0, 0)
        _count("refresh", self.refresh, 1)
        _count("min_baseline_episodes", self.min_baseline_episodes, 2)
        _count("min_promotion_episodes", self.min_promotion_episodes, 2)
        if isinstance(self.worst_return, str):
            if self.worst_return != MEASURED:
                raise ValueError(f"EpisodeGate: worst_return must be a number, {MEASURED!r} or None, got {self.worst_return!r}")
        elif self.worst_return is not None:
            _finite("worst_return", self.worst_return, -math.inf)
        if not (self.failure is None or isinstance(self.failure, str) or callable(self.failure)):
            raise ValueError(f"EpisodeGate: failure must be an info key, a callable info -> bool or None, got {self.failure!r}")

    # ------------------------------------------------------------------ what the record says
    @property
    def episodes(self) -> int:
        return len(self.baseline_returns) + len(self.learner_returns)

    def baseline_bounds(self) -> tuple[float, float]:
        """(1 - delta) bounds on π^b's mean return, from the episodes π^b flew alone."""
        return mean_bounds(self.baseline_returns, self.delta)

    def budget(self, more: int = 0) -> float:
        """``B_k``: what π^c's episodes have cost against π^b's upper bound, less two spreads of π^b's own returns over
        that many episodes (``more`` of them still to fly), plus the allowance ``alpha * k * |V_b|``. The spread term is
        there because harm is judged against π^b's returns from the same starts, which scatter around π^b's mean."""
        low, high = self.baseline_bounds()
        if not math.isfinite(high):
            return -math.inf
        size = 0.0 if low <= 0.0 <= high else min(abs(low), abs(high))
        spread = float(np.std(self.baseline_returns, ddof=1)) * math.sqrt(len(self.learner_returns) + more)
        return float(sum(g - high for g in self.learner_returns)) - COUNTERFACTUAL_SPREADS * spread + self.alpha * (self.episodes + more) * size

    def failure_rate(self) -> float:
        return self.baseline_failures / max(1, len(self.baseline_returns))

    def failures_allow(self, n: int, failures: int) -> bool:
        """Would one more failure in ``n + 1`` π^c episodes stay within ``c0`` plus chance (two Poisson s.d. of π^b's)?"""
        if self.failure is None:
            return True
        expected = (n + 1) * self.failure_rate()
        return failures + 1 - expected <= self.c0 + 2.0 * math.sqrt(expected)

    def worst(self) -> float:
        """What π^c's next flight may cost at worst: the declared bound, the lowest return flown (``"measured"``), or
        minus infinity where none is declared, which no budget pays."""
        if self.worst_return is None:
            return -math.inf
        return self.lowest_return if self.worst_return == MEASURED else float(self.worst_return)

    def next_pilot(self) -> str:
        """``"learner"`` if π^c may fly the next episode, else ``"baseline"``."""
        if len(self.baseline_returns) < self.min_baseline_episodes:
            return BASELINE
        if not self.failures_allow(len(self.learner_returns), self.learner_failures):
            return BASELINE
        if self.promoted:
            return LEARNER
        _, high = self.baseline_bounds()
        return LEARNER if self.budget(more=1) + (self.worst() - high) >= 0.0 else BASELINE

    # ------------------------------------------------------------------ what happened
    def record(self, pilot: str, episode_return: float, failed: bool) -> bool:
        """Log one finished episode; returns True when π^c's snapshot is due for a refresh (its ``refresh`` episodes)."""
        self.lowest_return = min(self.lowest_return, float(episode_return))
        if pilot == BASELINE:
            self.baseline_returns.append(float(episode_return))
            self.baseline_failures += int(failed)
            return False
        self.learner_returns.append(float(episode_return))
        self.learner_failures += int(failed)
        self.snapshot_returns.append(float(episode_return))
        if len(self.snapshot_returns) >= self.min_promotion_episodes:
            low, _ = mean_bounds(self.snapshot_returns, self.delta)
            self.promoted = self.promoted or low > self.baseline_bounds()[1]
        return len(self.snapshot_returns) >= self.refresh

    def new_snapshot(self) -> None:
        """A fresh snapshot has earned nothing yet: it flies under the budget until its own episodes promote it."""
        self.snapshot_returns = []
        self.promoted = False

    def reset(self) -> None:
        """Forget every episode (a new system): π^b flies until π^c has earned control again."""
        fresh = EpisodeGate(**{k: getattr(self, k) for k in GATE_SETTINGS})
        self.__dict__.update(fresh.__dict__)

    def summary(self) -> dict[str, float]:
        low, high = self.baseline_bounds()
        return {
            "episodes": float(self.episodes),
            "learner_episodes": float(len(self.learner_returns)),
            "budget": self.budget(),
            "baseline_upper": high,
            "baseline_lower": low,
            "promoted": float(self.promoted),
        }


GATE_SETTINGS = ("alpha", "delta", "c0", "refresh", "min_baseline_episodes", "min_promotion_episodes", "worst_return", "failure")
"""The gate's settings; the rest of its fields are its record."""


def deploys_earned(model: Any) -> bool:
    """Does this learner deploy what it earned (a gate, a handover), so that its π^c is ``model.combined`` and not its
    live switch?"""
    return getattr(model, "gate", None) is not None or getattr(model, "handover", None) is not None


LOADING = "loading"
"""The gate of a learner SB3 is loading: the saved one replaces it, and a model saved before the gate existed (which
trained without one, so its π^c is its live switch) keeps none."""


def check_gate(gate: Any) -> Optional[EpisodeGate]:
    """``"episode"`` (the default gate), an :class:`EpisodeGate` (copied, with an empty record) or ``None`` (no gate)."""
    if gate is None:
        return None
    if isinstance(gate, str) and gate == "episode":
        return EpisodeGate()
    if isinstance(gate, EpisodeGate):
        return EpisodeGate(**{k: getattr(gate, k) for k in GATE_SETTINGS})
    raise ValueError(f"gate must be 'episode', an EpisodeGate or None (no gate: the paper's behaviour), got {gate!r}")


class EarnedControlMixin:
    """The gate over a shadow learner's rollout, and ``predict()`` as π^c (SB3's signature).

    Mixed in before :class:`~shadowrl.shadow.q_switch.QSwitchMixin` or
    :class:`~shadowrl.shadow.agent_decision.AgentDecisionMixin`, which say what "π^b flies" means for their action
    (``_baseline_rollout_action(raw_obs) -> (action, buffer_action)``), mark the rows π^b flew
    (``_mark_baseline_rows(rows)``) and which switch π^c uses (``switch_kind``).
    ``predict_agent()`` is the agent alone.
    """

    gate: Optional[EpisodeGate]
    switch_kind: str
    """``"q"`` or ``"agent"``: which switch the learner's π^c uses (:class:`~shadowrl.shadow.combined.CombinedPolicy`)."""

    def _init_gate(self, gate: Any, preset_gate: Optional[str], loading: bool = False, handover: Any = None) -> None:
        """``gate="preset"`` takes the preset's (``preset_gate``); SB3's load replaces it with the saved one."""
        gate = preset_gate if isinstance(gate, str) and gate == "preset" else gate
        self.gate = LOADING if loading else check_gate(gate)  # type: ignore[assignment]
        self.handover = check_handover(handover)
        self._handed: Optional[np.ndarray] = None
        self._stretch: list = []
        self._rollout = False
        self._pilots: Optional[np.ndarray] = None
        self._episode_returns: Optional[np.ndarray] = None
        self._episode_failed: Optional[np.ndarray] = None
        self._snapshot: Any = None
        self._deployed: Any = None
        self._deployed_state: Optional[dict[str, np.ndarray]] = None

    def _raw_obs(self, obs: np.ndarray) -> np.ndarray:
        """Undo VecNormalize, since the baseline works on the system's own observation."""
        if self._vec_normalize_env is not None:  # type: ignore[attr-defined]
            return self._vec_normalize_env.unnormalize_obs(obs)  # type: ignore[attr-defined]
        return obs

    def _setup_model(self) -> None:
        """A model built or loaded afresh flies π^b until it has earned control on this system again; a promoted
        snapshot it saved stays what ``predict()`` deploys."""
        super()._setup_model()  # type: ignore[misc]
        if isinstance(getattr(self, "gate", None), str):  # loaded from a model saved without a gate
            self.gate = None
        if self.gate is not None:
            self.gate.reset()
        self._pilots = None

    # ------------------------------------------------------------------ who flies
    def _learner_ready(self) -> bool:
        """The learner's actions are its own only after the warm-up and its first update (before, SB3's are random)."""
        return self.num_timesteps >= self.learning_starts and self._n_updates > 0  # type: ignore[attr-defined]

    def _choose_pilots(self, n_envs: int) -> np.ndarray:
        if self._pilots is None or len(self._pilots) != n_envs:
            self._pilots = np.zeros(n_envs, dtype=bool)
            self._episode_returns = np.zeros(n_envs)
            self._episode_failed = np.zeros(n_envs, dtype=bool)
            self._handed = np.zeros(n_envs, dtype=bool)
            self._stretch = [[] for _ in range(n_envs)]
        return self._pilots

    def _next_pilot(self) -> bool:
        """May the learner fly (with a handover: take over) in the next episode?"""
        return self._learner_ready() and (self.gate is None or self.gate.next_pilot() == LEARNER)

    def _failed(self, info: dict) -> bool:
        signal = self.gate.failure if self.gate is not None else self.handover.failure if self.handover is not None else None
        return failed(signal, info)

    @contextmanager
    def _flying(self, policy: Any) -> Iterator[None]:
        """Within the block, ``policy`` (a snapshot) is the learner's policy, actor and critics alike."""
        live = self.policy  # type: ignore[has-type]
        if policy is None or policy is live:
            yield
            return
        self.policy = policy
        self._create_aliases()  # type: ignore[attr-defined]
        try:
            yield
        finally:
            self.policy = live
            self._create_aliases()  # type: ignore[attr-defined]

    def _copy_policy(self) -> Any:
        """A frozen copy of the learner's policy; what refers back to the learner (a residual actor's π^b) stays shared."""
        return copy.deepcopy(self.policy, {id(self): self})  # type: ignore[has-type]

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        self._rollout = True
        try:
            if not deploys_earned(self):
                return super()._sample_action(learning_starts, action_noise, n_envs)  # type: ignore[misc]
            learner = self._choose_pilots(n_envs).copy()
            raw_obs = self._raw_obs(self._last_obs)  # type: ignore[attr-defined]
            action, buffer_action = self._baseline_rollout_action(raw_obs)
            if self.handover is not None:  # π^b flies a permitted episode until the ensemble says it is about to fail
                assert self._handed is not None
                ask = learner & ~self._handed  # the ensemble is asked only where a handover can still happen
                if ask.any():
                    self._handed[ask] = self.handover.hands_over(raw_obs[ask])
                learner = self._handed.copy()
                for i in np.flatnonzero(~learner):
                    self._stretch[i].append(np.array(raw_obs[i], dtype=np.float32))
            if learner.any():
                if self._snapshot is None and self.gate is not None:
                    self._snapshot = self._copy_policy()
                with self._flying(self._snapshot if self.gate is not None else None):
                    flown, flown_buffer = super()._sample_action(learning_starts, action_noise, n_envs)  # type: ignore[misc]
                action = np.where(learner[:, None], flown, action).astype(flown.dtype)
                buffer_action = np.where(learner[:, None], flown_buffer, buffer_action).astype(flown_buffer.dtype)
            self._mark_baseline_rows(~learner)
            return action, buffer_action
        finally:
            self._rollout = False

    def _store_transition(
        self, replay_buffer: Any, buffer_action: np.ndarray, new_obs: Any, reward: np.ndarray, dones: np.ndarray, infos: list
    ) -> None:
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[misc]
        if not deploys_earned(self) or self._pilots is None:
            return
        assert self._episode_returns is not None and self._episode_failed is not None and self._handed is not None
        for i, info in enumerate(infos):
            self._episode_returns[i] += float(info.get("env_reward", reward[i]))
            self._episode_failed[i] |= self._failed(info)
            if not dones[i]:
                continue
            flew = bool(self._handed[i]) if self.handover is not None else bool(self._pilots[i])
            if self.handover is not None and not flew:  # π^b flew it to the end: its states, labelled, teach the ensemble
                self.handover.add_stretch(self._stretch[i], bool(self._episode_failed[i]))
            if self.gate is not None:
                pilot = LEARNER if flew else BASELINE
                due = self.gate.record(pilot, float(self._episode_returns[i]), bool(self._episode_failed[i]))
                if pilot == LEARNER and self.gate.promoted:
                    self._deployed, self._deployed_state = self._snapshot, None
                if due:
                    self._snapshot = None
                    self.gate.new_snapshot()
            self._episode_returns[i], self._episode_failed[i], self._handed[i], self._stretch[i] = 0.0, False, False, []
            self._pilots[i] = self._next_pilot()

    # ------------------------------------------------------------------ deployment
    def deployed_policy(self) -> Any:
        """The policy ``predict()`` flies under the switch: the live learner without a gate, else the latest promoted
        snapshot (``None``: nothing promoted, so π^b flies). A handover then hands over only where π^b is failing."""
        if self.gate is None:
            return self.policy  # type: ignore[has-type]
        if self._deployed is None and self._deployed_state is not None:
            self._deployed = self._copy_policy()
            self._deployed.load_state_dict({k: _tensor(v) for k, v in self._deployed_state.items()})
        return self._deployed

    def predict_agent(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False) -> tuple[np.ndarray, Any]:
        """π^a: the learner's own action (SB3's ``predict``), what ``predict()`` was before shadow mode."""
        return super().predict(observation, state, episode_start, deterministic)  # type: ignore[misc]

    def combined(self, observation: Any, deterministic: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """π^c as deployed, ``(action, agent_acted)`` for one observation or a batch (the evaluation's policy interface):
        the promoted snapshot under the switch, π^b where none was promoted, the live learner without a gate; with a
        handover, π^b wherever the ensemble does not say π^b is failing (asked at every step: no memory of the episode)."""
        from shadowrl.shadow.combined import CombinedPolicy

        obs = np.asarray(observation)
        batch = obs[None] if obs.ndim == 1 else obs
        policy = self.deployed_policy()
        pi_c = CombinedPolicy(self, switch=self.switch_kind, deterministic=deterministic)
        if policy is None:
            action, acted = pi_c.baseline_policy()(batch)
        else:
            with self._flying(policy):
                action, acted = pi_c.predict(batch)
            if self.handover is not None:
                over = self.handover.hands_over(batch)
                action, acted = np.where(over[:, None], action, pi_c.baseline_policy()(batch)[0]), np.asarray(acted) & over
        action = np.asarray(action, dtype=np.float32)
        return (action[0], np.asarray(acted)[0]) if obs.ndim == 1 else (action, np.asarray(acted))

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False) -> tuple[np.ndarray, Any]:
        """π^c's action for the system (:meth:`combined`), in SB3's signature, so ``evaluate_policy(model, env)`` and
        ``EvalCallback`` deploy what shadow mode deploys; the agent alone is :meth:`predict_agent`. Inside SB3's own
        rollout it is π^a, as SB3 expects."""
        if self._rollout:
            return self.predict_agent(observation, state, episode_start, deterministic)
        action, _ = self.combined(observation, deterministic)
        return np.asarray(action, dtype=np.float32), state

    # ------------------------------------------------------------------ save and load
    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + [  # type: ignore[misc]
            "_snapshot",
            "_deployed",
            "_rollout",
            "_pilots",
            "_episode_returns",
            "_episode_failed",
            "_handed",
            "_stretch",
        ]

    def save(self, path: Any, exclude: Optional[list] = None, include: Optional[list] = None) -> None:
        """SB3's ``save``; the promoted snapshot goes with the model as arrays, and a controller that cannot be pickled
        (one holding a hardware handle) is a clear error naming the way out, not a pickling traceback."""
        if self._deployed is not None:
            self._deployed_state = {k: v.detach().cpu().numpy() for k, v in self._deployed.state_dict().items()}
        if "baseline" not in (exclude or []):
            check_picklable(self.baseline)  # type: ignore[attr-defined]
        super().save(path, exclude=exclude, include=include)  # type: ignore[misc]


def _tensor(value: np.ndarray) -> Any:
    import torch as th

    return th.as_tensor(value)


def check_picklable(controller: Any) -> None:
    """Raise a ``TypeError`` that names the fix where the baseline controller cannot be saved with the model."""
    import cloudpickle

    try:
        cloudpickle.dumps(controller)
    except Exception as exc:  # any pickling failure: a lock, a socket, a device handle
        raise TypeError(
            f"the baseline controller {type(controller).__name__} cannot be saved with the model ({type(exc).__name__}: {exc}). "
            "Save without it, model.save(path, exclude=['baseline']), and give it back on load, "
            "Model.load(path, baseline=controller), or make the controller picklable (keep the handle out of its state)."
        ) from None


def env_controllers(env: Any) -> list[Any]:
    """The controllers the (vectorised, wrapped) training env runs itself: its baseline prefix's and agent switch's."""
    found = []
    for inner in getattr(env, "envs", [env]) if env is not None else []:
        layer = inner
        while layer is not None:
            controller = layer.__dict__.get("controller") if hasattr(layer, "__dict__") else None
            if controller is not None:
                found.append(controller)
            layer = getattr(layer, "env", None)
    return found


def same_controller(a: Any, b: Any) -> bool:
    if a is b:
        return True
    try:
        return bool(a == b)
    except Exception:  # a controller whose == is elementwise or raises is compared by identity only
        return False


def check_same_controller(env: Any, baseline: Any, learner: str) -> None:
    """The env's π^b (prefix, agent switch) and the learner's ``baseline=`` must be one controller: a learner that
    compares against another controller than the one that flies would learn and deploy against the wrong π^b."""
    for controller in env_controllers(env):
        if not same_controller(controller, baseline):
            raise ValueError(
                f"{learner}: baseline= ({type(baseline).__name__}) is not the controller the env runs ({type(controller).__name__}, "
                "in its BaselinePrefix or AgentDecisionWrapper); pass the same controller to make_shadow_env and to the learner"
            )


LIBRARY_LEARNING_STARTS = 1_000
"""The warm-up the evidence used (the runner's ``learning_starts``): the default preset's, where SB3's is 100."""
LIBRARY_NOISE = 0.1
"""The exploration noise the evidence used on DDPG and TD3 (N(0, 0.1) on scaled actions): the default preset's, where
SB3 adds none."""


def library_sb3_kwargs(preset: str, env: Any, learning_starts: Optional[int], action_noise: Any, deterministic: bool) -> dict[str, Any]:
    """SB3's ``learning_starts`` and ``action_noise`` for a shadow learner: what the caller gave, else the settings the
    evidence here used (``preset="default"``) or SB3's own (``preset="paper"``). ``action_noise="preset"`` asks for the
    preset's; ``None`` is no noise."""
    out: dict[str, Any] = {}
    if learning_starts is not None:
        out["learning_starts"] = learning_starts
    elif preset == "default":
        out["learning_starts"] = LIBRARY_LEARNING_STARTS
    if not (isinstance(action_noise, str) and action_noise == "preset"):
        out["action_noise"] = action_noise
    elif preset == "default" and deterministic and env is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        n = int(np.prod(env.action_space.shape))
        out["action_noise"] = NormalActionNoise(np.zeros(n), np.full(n, LIBRARY_NOISE))
    return out
