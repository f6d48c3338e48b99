"""A risk-triggered handover: π^b flies until an ensemble trained on π^b's own flights says it is about to fail.

Candidate B of decision 0037 (docs/decisions/0037-control-earned-from-returns.md). The classifiers learn "π^b's episode
fails from this state on" from stretches π^b flew to their end, with Monte Carlo labels (each state of such a stretch
is labelled by whether it ended in a failure), so nothing is extrapolated across actions: no critic is asked what an
unseen action would do. The learner takes over only where the ensemble's *minimum* (every member agrees) exceeds the
threshold, and only once π^b's own data holds enough failures; where π^b never fails (calm air), it never hands over.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch as th


def _positive_int(name: str, value: Any) -> int:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 1):
        raise ValueError(f"RiskHandover: {name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass
class RiskHandover:
    """Who flies within an episode: π^b until ``min_k p_k(π^b fails | s) > threshold``, the learner for the rest.

    :param threshold: τ, the ensemble minimum above which the learner takes over, in (0, 1)
    :param min_failures: no handover before π^b's own flights hold this many failures
    :param members: the ensemble's size (each trained on its own bootstrap of the data)
    :param hidden: the classifiers' hidden layers
    :param retrain_every: the ensemble is retrained after this many new π^b stretches
    :param steps: gradient steps per member and retraining (Adam, batch 256)
    :param max_states: the data keeps the latest this many states
    :param seed: the ensemble's initialisation and bootstraps
    :param every_state: hand over at every state once enabled, with no classifier asked (candidate E of decision 0044
        (docs/decisions/0044-residual-earned-candidates.md)): the learner may act wherever π^b has been seen to fail
    """

    threshold: float = 0.5
    min_failures: int = 20
    members: int = 5
    hidden: tuple = (64, 64)
    retrain_every: int = 10
    steps: int = 200
    max_states: int = 50_000
    seed: int = 0
    every_state: bool = False
    failure: Any = None
    """How a step's ``info`` says the system failed (an ``info`` key or a callable; ``shadowrl.shadow.earned``)."""
    states: list = field(default_factory=list, repr=False)
    labels: list = field(default_factory=list, repr=False)
    failures: int = 0
    stretches: int = 0
    _models: list = field(default_factory=list, repr=False)
    _since: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.threshold, (int, float)) and 0.0 < float(self.threshold) < 1.0):
            raise ValueError(f"RiskHandover: threshold must lie in (0, 1), got {self.threshold!r}")
        for name in ("min_failures", "members", "retrain_every", "steps", "max_states"):
            _positive_int(name, getattr(self, name))
        self.hidden = tuple(_positive_int("hidden", h) for h in self.hidden)
        if not isinstance(self.every_state, (bool, np.bool_)):
            raise ValueError(f"RiskHandover: every_state must be True or False, got {self.every_state!r}")

    @property
    def enabled(self) -> bool:
        return self.failures >= self.min_failures and (self.every_state or bool(self._models))

    def add_stretch(self, observations: list, failed: bool) -> None:
        """One stretch π^b flew to its end: every state labelled by whether it ended in a failure."""
        if not observations:
            return
        self.states.extend(np.asarray(o, dtype=np.float32) for o in observations)
        self.labels.extend([float(failed)] * len(observations))
        del self.states[: -self.max_states], self.labels[: -self.max_states]
        self.failures += int(failed)
        self.stretches += 1
        self._since += 1
        if not self.every_state and self.failures >= self.min_failures and (self._since >= self.retrain_every or not self._models):
            self.train()

    def train(self) -> None:
        """Each member on its own bootstrap of the data, ``steps`` Adam steps of binary cross-entropy."""
        x, y = th.as_tensor(np.stack(self.states)), th.as_tensor(np.asarray(self.labels, dtype=np.float32))[:, None]
        rng = np.random.default_rng([self.seed, self.stretches])
        generator = th.Generator().manual_seed(int(rng.integers(2**31)))
        models = []
        for _ in range(self.members):
            sizes = (x.shape[1], *self.hidden)
            layers: list[th.nn.Module] = []
            for a, b in zip(sizes, sizes[1:]):
                layers += [th.nn.Linear(a, b), th.nn.ReLU()]
            model = th.nn.Sequential(*layers, th.nn.Linear(sizes[-1], 1))
            with th.no_grad():
                for p in model.parameters():
                    p.copy_(th.randn(p.shape, generator=generator) * (1.0 / max(1, p.shape[-1])) ** 0.5)
            optimizer = th.optim.Adam(model.parameters(), lr=1e-3)
            boot = th.as_tensor(rng.integers(0, len(y), len(y)))
            for _ in range(self.steps):
                batch = boot[th.as_tensor(rng.integers(0, len(boot), min(256, len(boot))))]
                loss = th.nn.functional.binary_cross_entropy_with_logits(model(x[batch]), y[batch])
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            models.append(model.eval())
        self._models, self._since = models, 0

    def risk(self, observations: np.ndarray) -> np.ndarray:
        """The ensemble's minimum probability that π^b fails from each state; zeros before it is enabled."""
        obs = np.atleast_2d(np.asarray(observations, dtype=np.float32))
        if not self.enabled:
            return np.zeros(len(obs))
        with th.no_grad():
            p = th.stack([th.sigmoid(m(th.as_tensor(obs)))[:, 0] for m in self._models])
        return p.min(dim=0).values.numpy()

    def hands_over(self, observations: np.ndarray) -> np.ndarray:
        if self.every_state:
            return np.full(len(np.atleast_2d(observations)), self.enabled)
        return self.risk(observations) > self.threshold


RISK_SETTINGS = ("threshold", "min_failures", "members", "hidden", "retrain_every", "steps", "max_states", "seed", "every_state", "failure")
"""The handover's settings; the rest of its fields are its data and its ensemble."""
