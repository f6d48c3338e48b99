"""Network pieces: input rescaling (the policy networks see the observation mapped to [-1, 1]), and
inverted gradients for a bounded output (the agent switch's decision entry).

Why inside the network and not a wrapper: in shadow mode the baseline and the Q switch must keep
working on the system's own observation. A feature extractor changes only what the actor and the
critics see, so every switch, the replay buffer and saved models stay in the system's units.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor


class BoxRescaleExtractor(BaseFeaturesExtractor):
    """Affine map of a bounded ``Box`` observation from ``[low, high]`` to ``[-1, 1]``, then flatten.

    SB3's default ``FlattenExtractor`` passes raw values; with coordinates in [0, 10] the first
    layer's pre-activations are large, which makes DDPG's tanh actor saturate more easily.
    Dimensions with ``low == high`` are mapped to 0.
    """

    def __init__(self, observation_space: gym.spaces.Box) -> None:
        if not isinstance(observation_space, gym.spaces.Box):
            raise ValueError(f"obs_rescale needs a Box observation space, got {observation_space}")
        low = np.asarray(observation_space.low, dtype=np.float64)
        high = np.asarray(observation_space.high, dtype=np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError("obs_rescale needs finite observation_space bounds (low and high); use VecNormalize for unbounded observations")
        super().__init__(observation_space, int(np.prod(observation_space.shape)))
        span = high - low
        scale = np.where(span > 0, 2.0 / np.where(span > 0, span, 1.0), 0.0)
        centre = (high + low) / 2.0
        self.register_buffer("scale", th.as_tensor(scale.reshape(-1), dtype=th.float32))
        self.register_buffer("centre", th.as_tensor(centre.reshape(-1), dtype=th.float32))

    def forward(self, observations: th.Tensor) -> th.Tensor:
        flat = th.flatten(observations, start_dim=1)
        return (flat - self.centre) * self.scale


class InvertingTanh(th.nn.Module):
    """``tanh`` whose backward pass inverts gradients on chosen outputs (Hausknecht & Stone, ICLR 2016).

    A gradient that would push an output ``p`` in [-1, 1] further up is scaled by ``(1 - p) / 2``, one
    that pushes it down by ``(p + 1) / 2``: it fades as the output nears its bound instead of driving
    the pre-activation into saturation, where the deterministic policy gradient vanishes. Only the
    entries in ``indices`` are treated (the agent switch's decision entry); the others pass unchanged.
    The forward pass is exactly ``tanh``.
    """

    def __init__(self, indices: tuple[int, ...]) -> None:
        super().__init__()
        self.indices = tuple(indices)

    def forward(self, x: th.Tensor) -> th.Tensor:
        out = th.tanh(x)
        if out.requires_grad:
            p = out.detach()

            def invert(grad: th.Tensor) -> th.Tensor:
                grad = grad.clone()
                for i in self.indices:
                    g, q = grad[..., i], p[..., i]
                    # the loss is minimised: a negative gradient pushes the output up
                    grad[..., i] = th.where(g < 0, g * (1 - q) / 2, g * (q + 1) / 2)
                return grad

            out.register_hook(invert)
        return out


class _BoundedLinear(th.autograd.Function):
    """Forward ``clamp(x, -1, 1)``; backward the inverted gradient of Hausknecht & Stone on the unclamped ``x``."""

    @staticmethod
    def forward(ctx: Any, x: th.Tensor) -> th.Tensor:
        ctx.save_for_backward(x)
        return x.clamp(-1.0, 1.0)

    @staticmethod
    def backward(ctx: Any, grad: th.Tensor) -> th.Tensor:
        (x,) = ctx.saved_tensors
        # the loss is minimised: a negative gradient pushes x up. Past a bound the factor changes sign,
        # so the step points back inside: nothing saturates, however far x went.
        return th.where(grad < 0, grad * (1 - x) / 2, grad * (x + 1) / 2)


class InvertingLinear(th.nn.Module):
    """The final layer of Hausknecht & Stone (ICLR 2016) for chosen outputs: linear, bounded by inverted
    gradients instead of a squashing function; the other outputs keep ``tanh``.

    :class:`InvertingTanh` inverts gradients *after* the tanh, so tanh's own derivative still vanishes at
    saturation; here the decision entry has no tanh at all, as in the paper, and its forward pass clamps
    to [-1, 1] (so every action the env sees is in bounds).
    """

    def __init__(self, indices: tuple[int, ...]) -> None:
        super().__init__()
        self.indices = tuple(indices)

    def forward(self, x: th.Tensor) -> th.Tensor:
        out = th.tanh(x)
        cols = list(self.indices)
        return out.index_copy(-1, th.as_tensor(cols, device=x.device), _BoundedLinear.apply(x[..., cols]))


FINAL_LAYERS = {"inverting": InvertingTanh, "inverting_linear": InvertingLinear}
"""The non-plain forms of :data:`shadowrl.shadow.agent_switch.DECISION_GRADIENTS` and their final layers."""


def invert_decision_gradients(model: Any, form: str = "inverting") -> None:
    """Replace the final ``tanh`` of the actor (and its target) so the last action entry, the agent switch's
    decision, gets inverted gradients (``form``: a key of :data:`FINAL_LAYERS`). For DDPG and TD3
    (deterministic actors ending in ``nn.Tanh``)."""
    layer = FINAL_LAYERS.get(form)
    if layer is None:
        raise ValueError(f"decision_gradient form must be one of {tuple(FINAL_LAYERS)}, got {form!r}")
    for actor in (model.actor, model.actor_target):
        if not isinstance(actor.mu[-1], th.nn.Tanh):
            raise ValueError(f"invert_decision_gradients needs an actor ending in Tanh, got {actor.mu[-1]!r}")
        actor.mu[-1] = layer((actor.action_space.shape[0] - 1,))
