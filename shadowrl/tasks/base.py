"""What a task is to the runner: its env, its baseline, its options and its metrics.

A task turns validated options into fresh envs and its baseline controller. The method layer never sees a
task; the runner (``shadowrl.experiments``) picks one by the config's ``task`` field, and the report reads
the task's metric names to label what it shows.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional

import gymnasium as gym

from shadowrl.controllers import ControllerLike
from shadowrl.evaluation import Outcomes


@dataclass(frozen=True)
class Task:
    """One system to train on, with the controller already running there.

    :param name: registry key, the config's ``task``
    :param description: one line for ``python -m shadowrl list``
    :param defaults: every option with its default; an option outside these is an error that names it
    :param make_env: options -> a fresh env with its time limit; its ``unwrapped`` has ``get_scenario()``
        returning ``reset`` options that replay the episode start (the test set and regret need it)
    :param make_baseline: options -> the batched baseline controller
    :param check: options -> None, raising ``ValueError`` that names the option (cheap: no env is built)
    :param success: the ``info`` key that marks a successful end (``goal_rate`` in the logs); ``None``: the task has
        no success signal, and its evaluation reports no goal rate
    :param failure: the ``info`` key that marks a failed step (``collisions``, ``collision_rate`` in the logs); ``None``: none
    :param metrics: what the task's columns mean, for tables: column -> definition
    """

    name: str
    description: str
    defaults: Mapping[str, Any]
    make_env: Callable[[Mapping[str, Any]], gym.Env]
    make_baseline: Callable[[Mapping[str, Any]], ControllerLike]
    check: Callable[[Mapping[str, Any]], None] = lambda options: None
    success: Optional[str] = "is_success"
    failure: Optional[str] = "collision"
    metrics: Mapping[str, str] = field(default_factory=dict)

    @property
    def outcomes(self) -> Outcomes:
        """The ``info`` keys the evaluation and the training log read (:class:`shadowrl.evaluation.Outcomes`)."""
        return Outcomes(success=self.success, failure=self.failure)

    def options(self, given: Mapping[str, Any], where: str = "task_options") -> dict[str, Any]:
        """``given`` over the defaults, validated; an unknown option raises ``ValueError`` naming it and the known ones."""
        if not isinstance(given, Mapping):
            raise ValueError(f"{where} must be a mapping of option names to values, got {given!r}")
        unknown = sorted(set(given) - set(self.defaults))
        if unknown:
            raise ValueError(f"{where}: task {self.name!r} has no option(s) {unknown}; known: {sorted(self.defaults)}")
        # a YAML or JSON list and the tuple a default is written as are one value, and configs compare equal
        full = {k: tuple(v) if isinstance(v, list) else v for k, v in {**self.defaults, **given}.items()}
        try:
            self.check(full)
        except ValueError as exc:
            raise ValueError(f"{where} of task {self.name!r}: {exc}") from None
        return full

    def env_factory(self, options: Mapping[str, Any]) -> Callable[[], gym.Env]:
        full = self.options(options)
        return lambda: self.make_env(full)

    def baseline(self, options: Mapping[str, Any]) -> ControllerLike:
        return self.make_baseline(self.options(options))
