"""Baseline prefix (paper Sec. 4.2): each training episode starts with ``t_train`` baseline steps.

The prefix hands the agent states the baseline reaches ("jump-start"), e.g. the spot where the
go-to-goal controller is stuck behind an obstacle. It runs inside ``reset``, so the learner only
sees the state after the prefix, and the prefix transitions do not enter the replay buffer
(see ``docs/decisions.md`` for the comparison behind that choice).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Optional

import gymnasium as gym
import numpy as np

from shadowrl.controllers import ControllerLike, act
from shadowrl.scenarios import has_scenarios, scenario_of

T_TRAIN_DISTRIBUTIONS = ("none", "uniform", "geometric")


@dataclass(frozen=True)
class TTrain:
    """Distribution of the prefix length ``t_train``.

    - ``"none"``: no prefix (``t_train = 0``).
    - ``"uniform"``: ``t_train ~ U{low, ..., high}``.
    - ``"geometric"``: ``t_train = min(high, low + G)`` with ``G ~ Geometric(p) - 1``, mean ``low + (1-p)/p``.
    """

    dist: str = "uniform"
    low: int = 0
    high: int = 20
    p: float = 0.2

    def __post_init__(self) -> None:
        if self.dist not in T_TRAIN_DISTRIBUTIONS:
            raise ValueError(f"t_train.dist must be one of {T_TRAIN_DISTRIBUTIONS}, got {self.dist!r}")
        if not (isinstance(self.low, (int, np.integer)) and isinstance(self.high, (int, np.integer))):
            raise ValueError(f"t_train.low and t_train.high must be integers, got {self.low!r}, {self.high!r}")
        if not (0 <= self.low <= self.high):
            raise ValueError(f"t_train must satisfy 0 <= low <= high, got low={self.low}, high={self.high}")
        if not (0.0 < self.p <= 1.0):
            raise ValueError(f"t_train.p must lie in (0, 1], got {self.p!r}")

    def sample(self, rng: np.random.Generator) -> int:
        if self.dist == "none":
            return 0
        if self.dist == "uniform":
            return int(rng.integers(self.low, self.high + 1))
        return int(min(self.high, self.low + rng.geometric(self.p) - 1))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class BaselinePrefix(gym.Wrapper):
    """Run the baseline for a random ``t_train`` steps at the start of every episode.

    Put it *outside* the time limit, so prefix steps count towards the horizon. If the episode
    ends during the prefix (the baseline reached the goal), that episode is counted in
    ``prefix_only_episodes`` and a new one is started; it cost the system nothing against the
    baseline (regret 0), and the learner has nothing to learn from it. With fixed ``options`` the
    retry uses the same scenario without a prefix, so a fixed scenario is never replaced.

    ``reset`` info gains ``t_train`` (drawn), ``prefix_length`` (steps actually run),
    ``prefix_return``, ``scenario`` (the start scenario, if the env has ``get_scenario``),
    ``rng_state`` and ``prefix_only_episodes``. ``t_train`` is drawn from the env's own ``np_random``
    (so a seeded run stays one stream), and an env may draw from that generator at every step too
    (Gymnasium's lander: the engines' dispersion). ``rng_state`` is that generator's state right after
    the draw, before the first step: a counterfactual that replays ``scenario`` and then restores
    ``rng_state`` (``evaluation.episode_outcome(..., rng_state=...)``) flies in the episode's own noise.
    The step that ends the episode carries the same data under ``info["shadow_episode"]``, which the
    training logger uses for returns and regret. Every step's info carries ``env_reward``, the
    system's reward as a Python float.

    :param env: environment, usually already wrapped in a ``TimeLimit``
    :param controller: batched baseline ``obs -> action``
    :param t_train: prefix length distribution
    :param record: also put the prefix transitions into the reset info, as
        ``info["prefix_transitions"]`` (a list of ``(obs, action, reward, next_obs, terminated)``),
        for learners that store them (``ShadowDDPG(..., store_prefix=True)``)
    """

    def __init__(self, env: gym.Env, controller: ControllerLike, t_train: TTrain = TTrain(), record: bool = False) -> None:
        super().__init__(env)
        self.controller = controller
        self.t_train = t_train
        self.record = record
        self.prefix_only_episodes = 0
        self.prefix_steps_total = 0
        self._episode: dict[str, Any] = {}

    def set_t_train(self, t_train: TTrain) -> None:
        """Change the prefix distribution from the next episode on (a jump-start curriculum shortens it)."""
        if not isinstance(t_train, TTrain):
            raise ValueError(f"t_train must be a TTrain, got {t_train!r}")
        self.t_train = t_train

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        allow_prefix = True
        while True:
            obs, info = self.env.reset(seed=seed, options=options)
            seed = None
            scenario = scenario_of(self.env) if has_scenarios(self.env) else None
            t_train = self.t_train.sample(self.np_random) if allow_prefix else 0
            rng_state = self.np_random.bit_generator.state
            prefix_return, length, ended = 0.0, 0, False
            transitions = []
            for _ in range(t_train):
                action = act(self.controller, obs).astype(self.env.action_space.dtype)
                next_obs, reward, terminated, truncated, info = self.env.step(action)
                if self.record:
                    transitions.append((obs, action, float(reward), next_obs, bool(terminated)))
                obs = next_obs
                prefix_return += float(reward)
                length += 1
                if terminated or truncated:
                    ended = True
                    break
            self.prefix_steps_total += length
            if not ended:
                break
            self.prefix_only_episodes += 1
            allow_prefix = options is None
        self._episode = {
            "t_train": t_train,
            "prefix_length": length,
            "prefix_return": prefix_return,
            "scenario": scenario,
            "rng_state": rng_state,
            "prefix_only_episodes": self.prefix_only_episodes,
        }
        info = dict(info)
        info.update(self._episode)
        if self.record:
            info["prefix_transitions"] = transitions
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        info["env_reward"] = float(reward)  # float64, before any wrapper's penalty or VecEnv's float32
        if terminated or truncated:
            info["shadow_episode"] = dict(self._episode)
        return obs, reward, terminated, truncated, info


def store_prefix_transitions(algo: Any, replay_buffer: Any, dones: np.ndarray, decision: Optional[float] = None) -> int:
    """Add the baseline-prefix transitions of every episode that just restarted to ``replay_buffer``.

    The env reset itself after ``dones``; the prefix of the new episode is in its reset info (the env
    must be wrapped in ``BaselinePrefix(..., record=True)``). Actions are stored scaled, as SB3's
    off-policy algorithms store their own. With ``decision`` (the agent switch), the stored action is
    the augmented one, ``(a^b, decision)``: a transition labelled "the baseline acted". Returns the
    number of transitions added.
    """
    reset_infos = getattr(algo.env, "reset_infos", None)
    added = 0
    if reset_infos is None:
        return added
    space = algo.action_space
    for i, done in enumerate(dones):
        if not done:
            continue
        for obs, action, rew, next_obs, terminated in reset_infos[i].get("prefix_transitions", ()):
            if decision is not None:
                action = np.append(np.asarray(action, dtype=np.float64), decision)
            scaled = algo.policy.scale_action(np.clip(action, space.low, space.high))
            replay_buffer.add(obs[None], next_obs[None], scaled[None], np.array([rew]), np.array([terminated]), [{}])
            added += 1
    return added
