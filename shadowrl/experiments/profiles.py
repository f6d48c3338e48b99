"""Profiles: YAML files that scale budgets (steps, seeds, evaluation) without touching experiments.

A profile file holds ``name``, ``description``, ``defaults`` (config settings, by their flat names, applied to
every experiment where the setting applies: ``jsrl_max_horizon`` to the jump-start arms, ``q_margin`` to the Q
switches) and optionally ``overrides`` (``{experiment: {field: value}}``), ``experiments`` (the
registry experiments it covers; default: all), ``variants`` (``{variant: {field: value}}``) and
``variant_experiments`` (``{variant: [experiment, ...]}``: a variant that covers only some of them) and
``closed`` (why a study's remaining runs will not be made).

With variants, a profile is a controlled comparison: each covered experiment runs once per variant,
under the name ``EXPERIMENT-VARIANT`` (results in ``data/PROFILE/EXPERIMENT-VARIANT/``). A study
profile names no budget of its own beyond its ``defaults``, so its control is the shipped run of the
same experiment and seed, read at the same step.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Optional

import yaml

from shadowrl.experiments import registry
from shadowrl.experiments.config import ExperimentConfig, applies

PROFILE_DIR = os.path.join(os.path.dirname(__file__), "profiles")
PROFILE_KEYS = {"name", "description", "defaults", "overrides", "experiments", "variants", "variant_experiments", "closed"}
VARIANT_SEP = "-"
"""Between experiment and variant in a run-group name; registry names use only letters, digits and '_'."""
SHIPPED_PROFILE = "reduced"
"""The profile whose results ship complete in data/ (``make figures`` default): 5 seeds x 100k steps."""


@dataclass(frozen=True)
class Profile:
    name: str
    description: str
    defaults: dict[str, Any]
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    path: str = ""
    experiments: tuple[str, ...] = ()
    """Registry experiments covered; empty means all."""
    variants: dict[str, dict[str, Any]] = field(default_factory=dict)
    variant_experiments: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """Variants that cover only some of the profile's experiments (a confirmation narrowed before its runs)."""
    closed: str = ""
    """Why a study's remaining runs will not be made (a staged screen that finished, a study stopped by its rule); empty: open."""

    def __str__(self) -> str:
        return self.name

    @property
    def reference(self) -> str:
        """How a notebook parameter or a command line names this profile: its name if it is one of the package's
        files, else its YAML path."""
        return self.name if os.path.dirname(os.path.abspath(self.path)) == os.path.abspath(PROFILE_DIR) else os.path.abspath(self.path)

    def names(self) -> list[str]:
        """Every run-group name of the profile, variant-major (a sweep finishes one variant first)."""
        base = list(self.experiments or registry.EXPERIMENTS)
        if not self.variants:
            return base
        return [f"{exp}{VARIANT_SEP}{variant}" for variant in self.variants for exp in base if exp in self.variant_experiments.get(variant, base)]

    def split(self, name: str) -> tuple[str, Optional[str]]:
        """``EXPERIMENT-VARIANT`` -> (experiment, variant); a plain experiment name -> (name, None)."""
        if name not in self.names():
            variants = [n for n in self.names() if n.startswith(f"{name}{VARIANT_SEP}")]
            hint = f" (its variants here: {', '.join(variants)})" if variants else ""
            raise ValueError(f"profile {self.name!r} has no experiment {name!r}{hint}; it has: {', '.join(self.names())}")
        exp, _, variant = name.partition(VARIANT_SEP)
        return exp, (variant or None)

    def config(self, experiment: str) -> ExperimentConfig:
        """The experiment's (or ``EXPERIMENT-VARIANT``'s) config at this profile's budget."""
        exp, variant = self.split(experiment)
        base = registry.get(exp)
        own = {**self.overrides.get(exp, {}), **(self.variants[variant] if variant is not None else {})}
        switch = own.get("switch", self.defaults.get("switch", base.switch))
        peer = own.get("peer", self.defaults.get("peer", base.peer_kind))
        # a default applies where its setting does: jsrl_max_horizon to the jump-start arms, q_margin to the Q switches
        changes = {**{k: v for k, v in self.defaults.items() if applies(k, switch, peer)}, **own}
        if variant is not None:
            changes.update(name=experiment, description=f"{base.description} [{variant}]")
        try:
            return base.replace(**changes)
        except ValueError as exc:
            where = f"variant {variant!r} of " if variant else ""
            raise ValueError(f"profile {self.name!r} ({self.path}), {where}experiment {exp!r}: {exc}") from None

    def configs(self, experiments: Optional[list[str]] = None) -> list[ExperimentConfig]:
        return [self.config(name) for name in (experiments or self.names())]

    def total_steps(self, experiments: Optional[list[str]] = None) -> int:
        return sum(c.total_steps * len(c.seeds) for c in self.configs(experiments))

    def planned_runs(self, variant: Optional[str] = None) -> int:
        """How many runs the profile plans (each run group's seeds), or only those of one ``variant``."""
        if variant is not None and variant not in self.variants:
            raise ValueError(f"profile {self.name!r} has no variant {variant!r}; it has: {', '.join(self.variants) or 'none'}")
        return sum(len(self.config(n).seeds) for n in self.names() if variant is None or self.split(n)[1] == variant)


def available() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(PROFILE_DIR) if f.endswith(".yaml"))


def load(name_or_path: "str | Profile") -> Profile:
    """Load a profile by name (``smoke``, ``quick``, ``reduced``, ``paper``) or by YAML path; a loaded
    :class:`Profile` is returned as it is, so callers pass the loaded object down instead of its name."""
    if isinstance(name_or_path, Profile):
        return name_or_path
    path = name_or_path if name_or_path.endswith((".yaml", ".yml")) else os.path.join(PROFILE_DIR, f"{name_or_path}.yaml")
    if not os.path.exists(path):
        raise ValueError(f"unknown profile {name_or_path!r}; available: {', '.join(available())} (or a path to a .yaml file)")
    stat = os.stat(path)
    key = (os.path.abspath(path), stat.st_mtime_ns, stat.st_size)
    if key not in _LOADED:
        _LOADED[key] = _parse(path)
    return _LOADED[key]


_LOADED: dict[tuple[str, int, int], Profile] = {}
"""Profiles parsed in this process, by file and version: one ``make figures`` or CLI call parses each profile once,
however many studies read it (an edited file is parsed again)."""


def _parse(path: str) -> Profile:
    """The profile a YAML file declares, validated (every experiment's config built, with the field named)."""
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
        if exp not in registry.ALL_EXPERIMENTS:
            raise ValueError(f"profile {path}: overrides names unknown experiment {exp!r}")
    experiments = data.get("experiments") or []
    if not (isinstance(experiments, list) and all(isinstance(e, str) for e in experiments)):
        raise ValueError(f"profile {path}: 'experiments' must be a list of experiment names")
    for exp in experiments:
        if exp not in registry.ALL_EXPERIMENTS:
            raise ValueError(f"profile {path}: experiments names unknown experiment {exp!r}; known: {', '.join(registry.ALL_EXPERIMENTS)}")
    variants = data.get("variants") or {}
    if not isinstance(variants, dict) or not all(isinstance(v, dict) for v in variants.values()):
        raise ValueError(f"profile {path}: 'variants' must map variant names to mappings of ExperimentConfig fields")
    for variant, fields in variants.items():
        if not (isinstance(variant, str) and variant and all(c.isalnum() or c == "_" for c in variant)):
            raise ValueError(f"profile {path}: variant name {variant!r} must be letters, digits and '_'")
        if "name" in fields:
            raise ValueError(f"profile {path}: variant {variant!r} may not set 'name' (it is EXPERIMENT{VARIANT_SEP}{variant})")
    narrowed = data.get("variant_experiments") or {}
    if not isinstance(narrowed, dict) or not all(isinstance(v, list) for v in narrowed.values()):
        raise ValueError(f"profile {path}: 'variant_experiments' must map variant names to lists of the profile's experiments")
    for variant, exps in narrowed.items():
        if variant not in variants:
            raise ValueError(f"profile {path}: variant_experiments names unknown variant {variant!r}; known: {', '.join(variants)}")
        outside = sorted(set(exps) - set(experiments or registry.EXPERIMENTS))
        if outside:
            raise ValueError(f"profile {path}: variant_experiments of {variant!r} names {outside}, not among the profile's experiments")
    profile = Profile(
        name=str(data["name"]),
        description=str(data.get("description", "")),
        defaults=defaults,
        overrides=overrides,
        path=path,
        experiments=tuple(experiments),
        variants=variants,
        variant_experiments={v: tuple(e) for v, e in narrowed.items()},
        closed=str(data.get("closed") or ""),
    )
    profile.configs()  # validate every experiment at this budget now, with the field named
    return profile
