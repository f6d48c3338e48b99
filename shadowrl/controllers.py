"""The controller protocol: the conventional policy that shadow mode trains beside.

A controller is any callable ``obs -> action`` that is *batched over a leading axis*:
``(n, obs_dim) -> (n, act_dim)``. It sees the environment's raw observation (never a normalised
one). Users plug in their own controller; the shadow-mode parts know nothing else about it.
Each task brings its own (``shadowrl.tasks``: the reach-avoid go-to-goal baseline, Gymnasium's lunar-lander pilot).
"""

from __future__ import annotations

from typing import Callable, Protocol, runtime_checkable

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
