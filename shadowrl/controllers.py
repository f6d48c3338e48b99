"""The controller protocol: the conventional policy that shadow mode trains beside.

A controller is any callable ``obs -> action`` that is *batched over a leading axis*:
``(n, obs_dim) -> (n, act_dim)``, and a *pure function of the observation*: shadow mode calls it on the system and on
whole replay minibatches (the Q switch's target, the agent switch's penalty, counterfactuals), so an internal state (a
PID's integral) or a side effect would break it. State goes into the observation (:class:`PIDObservation`, read by
:class:`PID`). It sees the environment's raw observation (never a normalised one). The learners save it with the model
by pickling; one that holds a hardware handle is saved without it (``model.save(path, exclude=["baseline"])``) and
given back on load (``Model.load(path, baseline=controller)``). Users plug in their own controller; the shadow-mode
parts know nothing else about it.
Each task brings its own (``shadowrl.tasks``: the reach-avoid go-to-goal baseline, Gymnasium's lunar-lander pilot).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np


@runtime_checkable
class Controller(Protocol):
    """A batched baseline policy ``(n, obs_dim) -> (n, act_dim)``."""

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


ControllerLike = Callable[[np.ndarray], np.ndarray]


def act(controller: ControllerLike, obs: np.ndarray) -> np.ndarray:
    """Call a batched controller on one observation or a batch; the result has the same batching.

    Raises ``ValueError`` if the controller returns a non-finite action, so a broken baseline is
    caught where it happens rather than deep inside the environment.
    """
    obs = np.asarray(obs)
    single = obs.ndim == 1
    actions = np.asarray(controller(obs[None] if single else obs), dtype=np.float64)
    if actions.ndim != 2 or actions.shape[0] != (1 if single else obs.shape[0]):
        raise ValueError(
            f"controller must map a batch (n, obs_dim) to actions (n, act_dim); got output shape {actions.shape} "
            f"for input shape {(1,) + obs.shape if single else obs.shape}"
        )
    if not np.all(np.isfinite(actions)):
        raise ValueError("controller returned a non-finite action")
    return actions[0] if single else actions


# ---------------------------------------------------------------------- a controller with state, kept pure
# Shadow mode calls π^b on whole replay minibatches (the Q switch's TD target, the agent switch's penalty) as well as on
# the system: a controller must be a pure function of the observation. A PID's integral is state, so it travels in the
# observation instead (PIDObservation), and the PID reads it there (PID): the learner then sees the same state too.


class PIDObservation(gym.Wrapper):
    """Append a PID's state to the observation: ``[..., error, integral of error, previous error]``.

    ``error(obs)`` is the control error of one raw observation (setpoint minus measurement). The integral advances by
    ``error * dt`` on every step and is clipped to ``±integral_limit`` (anti-windup) where one is given; both restart at
    ``reset``. The state is part of the observation, so :class:`PID` is a pure function of it, and replaying a
    transition replays its controller state.
    """

    def __init__(self, env: gym.Env, error: Callable[[np.ndarray], float], dt: float, integral_limit: float | None = None) -> None:
        super().__init__(env)
        if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"PIDObservation: dt must be a finite number > 0, got {dt!r}")
        if integral_limit is not None and not (isinstance(integral_limit, (int, float)) and integral_limit > 0):
            raise ValueError(f"PIDObservation: integral_limit must be None or a number > 0, got {integral_limit!r}")
        box = env.observation_space
        if not isinstance(box, gym.spaces.Box) or len(box.shape) != 1:
            raise ValueError(f"PIDObservation needs a 1-D Box observation space, got {box}")
        self.error, self.dt, self.integral_limit = error, float(dt), integral_limit
        big = np.full(3, np.inf, dtype=box.dtype)
        self.observation_space = gym.spaces.Box(np.append(box.low, -big), np.append(box.high, big), dtype=box.dtype)
        self._integral, self._previous = 0.0, 0.0

    def _augment(self, obs: np.ndarray, e: float) -> np.ndarray:
        return np.append(obs, [e, self._integral, self._previous]).astype(self.observation_space.dtype)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(**kwargs)
        e = float(self.error(obs))
        self._integral, self._previous = 0.0, e
        return self._augment(obs, e), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        e = float(self.error(obs))
        self._integral += e * self.dt
        if self.integral_limit is not None:
            self._integral = float(np.clip(self._integral, -self.integral_limit, self.integral_limit))
        augmented = self._augment(obs, e)
        self._previous = e
        return augmented, reward, terminated, truncated, info


@dataclass(frozen=True)
class PID:
    """A PID controller, batched and pure: it reads ``[error, integral, previous error]`` from the last three entries
    of a :class:`PIDObservation` observation, so it gives the same action for the same observation wherever it is
    called (the system, a replay minibatch, a counterfactual). ``u = kp·e + ki·∫e + kd·(e − e_prev)/dt + bias``,
    clipped to ``[low, high]``, as a ``(n, 1)`` action."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    dt: float = 1.0
    bias: float = 0.0
    low: float = -np.inf
    high: float = np.inf

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        e, integral, previous = obs[:, -3], obs[:, -2], obs[:, -1]
        u = self.kp * e + self.ki * integral + self.kd * (e - previous) / self.dt + self.bias
        return np.clip(u, self.low, self.high)[:, None]


class ValueEquality:
    """Controllers that are equal when they are of one class with equal settings: the learner's check that the env and
    the learner run one controller (:func:`shadowrl.shadow.earned.check_same_controller`) then accepts two instances
    built from the same options, as the runner builds them."""

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and vars(self) == vars(other)

    def __hash__(self) -> int:
        return hash((type(self).__name__, repr(sorted(vars(self).items()))))
