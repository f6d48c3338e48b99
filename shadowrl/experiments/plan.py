"""Which runs a profile has and where each stands (done, missing, stale, corrupt), and how long the rest take.

Reads the results cache only; the sweep (:mod:`shadowrl.experiments.sweep`) trains what this finds missing.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from typing import Any, Optional

from shadowrl.experiments import cache, machine, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.experiments.config import ExperimentConfig


@dataclass(frozen=True)
class Run:
    key: RunKey
    config: ExperimentConfig


def plan(profile: profiles.Profile, experiments: Optional[list[str]], data_dir: str, seeds: Optional[list[int]] = None) -> list[tuple[Run, str]]:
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


def _here_first(metas: list[dict[str, Any]], here: str) -> list[dict[str, Any]]:
    """The runs made on this machine's CPU model if there is one, else all: a sweep on a machine twice as fast
    as the last one would otherwise defer runs that fit (seen 2026-12-18: an AMD EPYC after an Intel Xeon)."""
    same = [meta for meta in metas if meta.get("cpu_model") == here]
    return same or metas


def expected_wall_times(profile: profiles.Profile, data_dir: str, cpu_model: Optional[str] = None) -> dict[str, float]:
    """Per experiment of ``profile``, the mean wall time (s) of its done runs in ``data_dir``, from their ``meta.json``.

    An experiment with no done run gets the mean over every done run of the profile. A profile with no done
    run at all (a follow-up's first sweep) gets its steps over the mean throughput (``steps_per_s``) of the
    finished runs of any profile in ``data_dir`` that share its task and algorithm, or of every finished run
    where none does (a lunar-lander TD3 step costs about three reach-avoid DDPG steps); with none anywhere the
    dict is empty. Each mean reads only the runs made on ``cpu_model`` (default: this machine's, as
    ``meta.json`` records it) where it has any. Wall time is measured under whatever else ran beside the run,
    so this is an estimate for a sweep at the same number of workers on the same machine."""
    here = machine.cpu_model() if cpu_model is None else cpu_model
    metas: dict[str, list[dict[str, Any]]] = {}
    for run, state in plan(profile, None, data_dir):
        if state == "done":
            metas.setdefault(run.key.experiment, []).append(cache.read_meta(cache.run_dir(data_dir, run.key)))
    if not metas:
        rates: dict[tuple[Any, Any], list[dict[str, Any]]] = {}
        for done in glob.glob(os.path.join(data_dir, "*", "*", "seed_*", cache.DONE)):
            meta = cache.read_meta(os.path.dirname(done))
            kind = (meta.get("config", {}).get("task", "reach_avoid"), meta.get("config", {}).get("algo"))
            rates.setdefault(kind, []).append(meta)
        if not rates:
            return {}
        every = [meta for group in rates.values() for meta in group]
        expected = {}
        for config in profile.configs():
            alike = [float(meta["steps_per_s"]) for meta in _here_first(rates.get((config.task, config.algo), every), here)]
            expected[config.name] = config.total_steps / (sum(alike) / len(alike))
        return expected
    times = {name: [float(meta["wall_time_s"]) for meta in _here_first(group, here)] for name, group in metas.items()}
    every = [float(meta["wall_time_s"]) for meta in _here_first([meta for group in metas.values() for meta in group], here)]
    fallback = sum(every) / len(every)
    return {name: (sum(times[name]) / len(times[name]) if name in times else fallback) for name in profile.names()}
