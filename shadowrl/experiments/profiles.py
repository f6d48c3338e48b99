"""Profiles: YAML files that scale budgets (steps, seeds, evaluation) without touching experiments.

A profile file holds ``name``, ``description``, ``defaults`` (config fields applied to every
experiment) and optionally ``overrides`` (``{experiment: {field: value}}``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Optional

import yaml

from shadowrl.experiments import registry
from shadowrl.experiments.config import ExperimentConfig

PROFILE_DIR = os.path.join(os.path.dirname(__file__), "profiles")
PROFILE_KEYS = {"name", "description", "defaults", "overrides"}
SHIPPED_PROFILE = "reduced"
"""The profile whose results ship complete in data/ (``make figures`` default): 5 seeds x 100k steps."""


@dataclass(frozen=True)
class Profile:
    name: str
    description: str
    defaults: dict[str, Any]
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    path: str = ""

    def config(self, experiment: str) -> ExperimentConfig:
        """The experiment's config at this profile's budget."""
        base = registry.get(experiment)
        changes = {**self.defaults, **self.overrides.get(experiment, {})}
        try:
            return base.replace(**changes)
        except ValueError as exc:
            raise ValueError(f"profile {self.name!r} ({self.path}): {exc}") from None

    def configs(self, experiments: Optional[list[str]] = None) -> list[ExperimentConfig]:
        return [self.config(name) for name in (experiments or list(registry.EXPERIMENTS))]

    def total_steps(self, experiments: Optional[list[str]] = None) -> int:
        return sum(c.total_steps * len(c.seeds) for c in self.configs(experiments))


def available() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(PROFILE_DIR) if f.endswith(".yaml"))


def load(name_or_path: str) -> Profile:
    """Load a profile by name (``smoke``, ``quick``, ``reduced``, ``paper``) or by YAML path."""
    path = name_or_path if name_or_path.endswith((".yaml", ".yml")) else os.path.join(PROFILE_DIR, f"{name_or_path}.yaml")
    if not os.path.exists(path):
        raise ValueError(f"unknown profile {name_or_path!r}; available: {', '.join(available())} (or a path to a .yaml file)")
    with open(path) as f:
        try:
            data = yaml.safe_load(f)
        except yaml.YAMLError as exc:
            raise ValueError(f"profile {path}: invalid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"profile {path}: must be a mapping with keys {sorted(PROFILE_KEYS)}")
    unknown = set(data) - PROFILE_KEYS
    if unknown:
        raise ValueError(f"profile {path}: unknown key(s) {sorted(unknown)}; allowed: {sorted(PROFILE_KEYS)}")
    for key in ("name", "defaults"):
        if key not in data:
            raise ValueError(f"profile {path}: missing key {key!r}")
    defaults = data.get("defaults") or {}
    overrides = data.get("overrides") or {}
    if not isinstance(defaults, dict):
        raise ValueError(f"profile {path}: 'defaults' must be a mapping of ExperimentConfig fields")
    if not isinstance(overrides, dict) or not all(isinstance(v, dict) for v in overrides.values()):
        raise ValueError(f"profile {path}: 'overrides' must map experiment names to mappings of fields")
    for exp in overrides:
        if exp not in registry.EXPERIMENTS:
            raise ValueError(f"profile {path}: overrides names unknown experiment {exp!r}")
    profile = Profile(name=str(data["name"]), description=str(data.get("description", "")), defaults=defaults, overrides=overrides, path=path)
    profile.configs()  # validate every experiment at this budget now, with the field named
    return profile
