"""Which runs a profile has and where each stands (done, missing, stale, corrupt), and how long the rest take.

Reads the results cache only; the sweep (:mod:`shadowrl.experiments.sweep`) trains what this finds missing.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from typing import Any, Optional

from shadowrl.experiments import cache, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.experiments.config import ExperimentConfig


@dataclass(frozen=True)
class Run:
    key: RunKey
    config: ExperimentConfig


def plan(
    profile: profiles.Profile, experiments: Optional[list[str]], data_dir: str, seeds: Optional[list[int]] = None
) -> list[tuple[Run, str]]:
    """Every run of the selection with its cache status (done, missing, stale, corrupt).

    ``seeds`` narrows each experiment to those of its profile seeds (a staged screen runs one seed first);
    a seed the profile does not have is an error, so a typo cannot silently select nothing.
    """
    runs = []
    for config in profile.configs(experiments):
        if seeds is not None:
            unknown = sorted(set(seeds) - set(config.seeds))
            if unknown:
                raise ValueError(f"seeds: {unknown} not in profile {profile.name!r} seeds {list(config.seeds)} of {config.name}")
        for seed in config.seeds:
            if seeds is not None and seed not in seeds:
                continue
            key = RunKey(profile.name, config.name, seed)
            runs.append((Run(key, config), cache.status(data_dir, key, config)))
    return runs


def expected_wall_times(profile: profiles.Profile, data_dir: str) -> dict[str, float]:
    """Per experiment of ``profile``, the mean wall time (s) of its done runs in ``data_dir``, from their ``meta.json``.

    An experiment with no done run gets the mean over every done run of the profile. A profile with no done
    run at all (a follow-up's first sweep) gets its steps over the mean throughput (``steps_per_s``) of the
    finished runs of any profile in ``data_dir`` that share its task and algorithm, or of every finished run
    where none does (a lunar-lander TD3 step costs about three reach-avoid DDPG steps); with none anywhere the
    dict is empty. Wall time is measured under whatever else ran beside the run, so this is an estimate for a
    sweep at the same number of workers on the same machine."""
    times: dict[str, list[float]] = {}
    for run, state in plan(profile, None, data_dir):
        if state == "done":
            times.setdefault(run.key.experiment, []).append(float(cache.read_meta(cache.run_dir(data_dir, run.key))["wall_time_s"]))
    if not times:
        rates: dict[tuple[Any, Any], list[float]] = {}
        for done in glob.glob(os.path.join(data_dir, "*", "*", "seed_*", cache.DONE)):
            meta = cache.read_meta(os.path.dirname(done))
            kind = (meta.get("config", {}).get("task", "reach_avoid"), meta.get("config", {}).get("algo"))
            rates.setdefault(kind, []).append(float(meta["steps_per_s"]))
        if not rates:
            return {}
        every = [r for rs in rates.values() for r in rs]
        expected = {}
        for config in profile.configs():
            alike = rates.get((config.task, config.algo), every)
            expected[config.name] = config.total_steps / (sum(alike) / len(alike))
        return expected
    every = [t for ts in times.values() for t in ts]
    fallback = sum(every) / len(every)
    return {name: (sum(times[name]) / len(times[name]) if name in times else fallback) for name in profile.names()}
