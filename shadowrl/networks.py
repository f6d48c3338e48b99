"""Network input rescaling: the policy networks see the observation mapped to [-1, 1].

Why inside the network and not a wrapper: in shadow mode the baseline and the Q switch must keep
working on the system's own observation. A feature extractor changes only what the actor and the
critics see, so every switch, the replay buffer and saved models stay in the system's units.
"""

from __future__ import annotations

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
