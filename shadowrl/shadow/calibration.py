"""How far the critic is off on what actually ran: the margin the Q switch's calibrated rule asks the agent to clear.

With ``q_bootstrap="switch"`` the critic estimates the value of an action followed by the combined policy, so on every
executed step its prediction ``Q(s_t, a_t)`` has a sample to be checked against: the discounted return that followed,
``G_t``. The calibration error is the root mean square of ``Q(s_t, a_t) - G_t`` over the most recent executed steps
of terminated episodes, with the critic as it is now (``per="step"``), or the root mean square of each checked episode's
mean ``Q(s_t, a_t) - G_t`` (``per="episode"``): the error of the critic's mean, without most of the single returns'
own spread. Before the critic has been checked at all it is infinite, so an untrained critic hands nothing over.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

import numpy as np

ERROR_MEASURES = ("step", "episode")
"""What :meth:`CriticCalibration.update` averages: single steps' errors, or each episode's mean error."""


class CriticCalibration:
    """Recent executed steps and their returns-to-go; :meth:`error` re-reads them with the current critic.

    :param gamma: the learner's discount
    :param window: how many of the latest executed steps are checked (whole episodes; the oldest drop out)
    :param per: ``"step"``, the root mean square of ``Q - G`` over steps, or ``"episode"``, over episodes' mean ``Q - G``
    """

    def __init__(self, gamma: float, window: int, per: str = "step") -> None:
        if per not in ERROR_MEASURES:
            raise ValueError(f"per must be one of {ERROR_MEASURES}, got {per!r}")
        self.gamma, self.window, self.per = float(gamma), int(window), per
        self._episodes: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque()
        self._steps = 0
        self._current: list[tuple[np.ndarray, np.ndarray, float]] = []
        self.value = float("inf")
        """The error as last computed (:meth:`update`); infinite until then."""

    def record(self, obs: np.ndarray, action: np.ndarray, reward: float, terminated: bool, truncated: bool) -> None:
        """One executed step (the observation as the critic sees it, the scaled action); an episode that ends by a time
        limit is dropped, since its return-to-go misses the rest."""
        self._current.append((np.asarray(obs, dtype=np.float32), np.asarray(action, dtype=np.float32), float(reward)))
        if not (terminated or truncated):
            return
        steps, self._current = self._current, []
        if truncated and not terminated:
            return
        rewards = np.array([r for _, _, r in steps])
        returns = np.zeros_like(rewards)
        running = 0.0
        for t in range(len(rewards) - 1, -1, -1):
            running = rewards[t] + self.gamma * running
            returns[t] = running
        self._episodes.append((np.stack([o for o, _, _ in steps]), np.stack([a for _, a, _ in steps]), returns))
        self._steps += len(steps)
        while len(self._episodes) > 1 and self._steps - len(self._episodes[0][2]) >= self.window:
            self._steps -= len(self._episodes.popleft()[2])

    def update(self, predict: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> float:
        """Recompute :attr:`value` with ``predict(obs, actions) -> Q`` (the decision's reduced critic value)."""
        if not self._episodes:
            return self.value
        obs = np.concatenate([e[0] for e in self._episodes])
        actions = np.concatenate([e[1] for e in self._episodes])
        returns = np.concatenate([e[2] for e in self._episodes])
        error = predict(obs, actions) - returns
        if self.per == "episode":
            ends = np.cumsum([len(e[2]) for e in self._episodes])[:-1]
            error = np.array([part.mean() for part in np.split(error, ends)])
        self.value = float(np.sqrt(np.mean(error**2)))
        return self.value

    def __getstate__(self) -> dict:
        """A saved model keeps the error it decides with, not the steps behind it."""
        state = self.__dict__.copy()
        state["_episodes"], state["_current"], state["_steps"] = deque(), [], 0
        return state
