"""Replayable episode starts for any Gymnasium env: the test set and the regret logs need them.

The evaluation protocol (``shadowrl.evaluation``) and the training logs (``shadowrl.callbacks``) replay an
episode's start with ``reset(options=env.unwrapped.get_scenario())``. An env of this package has
``get_scenario()``; a Gymnasium env has not, but a reset seed determines its start (all its randomness
comes from ``self.np_random``). :class:`SeededReset` reseeds every episode from a seed of its own stream
and remembers it, so the start is ``{"seed": s}`` and replays exactly.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np

SEED_KEY = "seed"


class SeededReset(gym.Wrapper):
    """Every episode starts from a recorded seed; ``reset(options={"seed": s})`` replays that start.

    Without a seed, a reset draws the episode's seed from the wrapper's own generator (seeded by the first
    ``reset(seed=...)``), so a training run stays deterministic and each of its episodes is replayable.
    ``get_scenario`` is reachable as ``env.unwrapped.get_scenario()`` through gymnasium's wrapper attribute
    lookup via :func:`scenario_of`.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._seeds = np.random.default_rng()
        self._episode_seed: Optional[int] = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        options = dict(options or {})
        replay = options.pop(SEED_KEY, None)
        if replay is not None:
            episode_seed = int(replay)
        else:
            if seed is not None:
                self._seeds = seed_stream(int(seed))
            episode_seed = int(self._seeds.integers(2**31 - 1)) if seed is None else int(seed)
        self._episode_seed = episode_seed
        return self.env.reset(seed=episode_seed, options=options or None)

    def get_scenario(self) -> dict[str, Any]:
        """The current episode's start as ``reset`` options."""
        if self._episode_seed is None:
            raise RuntimeError("call reset() before get_scenario()")
        return {SEED_KEY: self._episode_seed}


def seed_stream(seed: int) -> np.random.Generator:
    """The generator of episode seeds after ``reset(seed=seed)``: the first episode's seed is ``seed`` itself,
    the n-th after it the n-th draw ``integers(2**31 - 1)`` of this stream."""
    return np.random.default_rng([int(seed), 0x5CE])


def episode_seeds(seed: int, n: int) -> list[int]:
    """The seeds of the first ``n`` episodes after ``reset(seed=seed)``, as :class:`SeededReset` gives them."""
    stream = seed_stream(seed)
    return [int(seed)] + [int(stream.integers(2**31 - 1)) for _ in range(n - 1)]


def seeded_reset_of(env: gym.Env) -> "SeededReset | None":
    """The :class:`SeededReset` in ``env``'s wrapper chain, or ``None``: an env whose starts are reset seeds."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, SeededReset):
            return env
        env = env.env
    return None


def scenario_of(env: gym.Env) -> dict[str, Any]:
    """``get_scenario()`` of the env or of the :class:`SeededReset` inside it."""
    if hasattr(env.unwrapped, "get_scenario"):
        return env.unwrapped.get_scenario()
    return env.get_wrapper_attr("get_scenario")()


def has_scenarios(env: gym.Env) -> bool:
    if hasattr(env.unwrapped, "get_scenario"):
        return True
    try:
        env.get_wrapper_attr("get_scenario")
    except AttributeError:
        return False
    return True
