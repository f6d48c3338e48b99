"""The results cache: one directory per (profile, experiment, seed) under ``data/``.

Layout: ``DATA/PROFILE/EXPERIMENT/seed_N/`` with ``eval.csv``, ``train.csv``, ``meta.json``,
``model.zip`` (only for experiments with ``save_model``) and the final marker ``DONE``.

A run trains into a sibling temporary directory, writes ``meta.json`` and ``DONE`` there, and is
then renamed into place in one ``os.replace`` (:func:`shadowrl.experiments.execute.execute`; this module only reads). So at any moment, ``kill -9`` included, a
directory under its final name is complete, and a temporary one never counts. A run counts as
done only if ``DONE`` holds the hash of the config it was trained with and its files parse.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
from dataclasses import dataclass
from typing import Any

from shadowrl.experiments.config import ExperimentConfig

DONE = "DONE"
META = "meta.json"
REQUIRED = ("eval.csv", "train.csv", META)


HASH_OMITTED_AT_DEFAULT = {
    "gate": None,
    "obs_rescale": False,
    "decision_rule": "threshold",
    "decision_map": "linear",
    "decision_noise": None,
    "decision_gradient": "plain",
    "decision_init": "random",
    "train_freq": 1,
    "train_freq_unit": "step",
    "gradient_steps": 1,
    "test_seed_offset": 1_000_000,
    "peer": None,
    "jsrl_max_horizon": 50,
    "jsrl_stages": 10,
    "jsrl_tolerance": 0.05,
    "residual_scale": 1.0,
    "residual_init": "zero",
    "warmup": "switch",
    "q_k": 1.0,
    "q_residual": None,
    "q_bc": None,
    "q_calibrated": None,
    "q_floor": None,
    "q_floor_error": "step",
}
"""Fields added after runs were shipped, left out of the hash at their default: a run made before the
field existed behaves exactly as one with the default, so its cache entry stays valid."""


def _same(a: Any, b: Any) -> bool:
    """Option values equal after JSON (a tuple default and the list a YAML file gives are the same)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def hashed_fields(config: ExperimentConfig) -> dict[str, Any]:
    """What the hash covers: the config without the seed list and description, in the form the shipped runs
    were hashed in. A reach-avoid config hashes as before tasks existed: ``reward`` and ``epsilon`` as fields,
    its other options as ``env_kwargs`` where they differ from the task's defaults, and no ``task`` field."""
    d = config.to_dict()
    d.pop("seeds")
    d.pop("description")
    d.pop("preset")  # resolved into the switch's own fields, which are hashed
    for name, default in HASH_OMITTED_AT_DEFAULT.items():
        if d.get(name) == default:
            d.pop(name)
    if d["task"] == "reach_avoid":
        from shadowrl.tasks import reach_avoid

        options = d.pop("task_options")
        d.pop("task")
        for key in reach_avoid.LEGACY_FIELDS:
            d[key] = options.pop(key)
        d["env_kwargs"] = {k: v for k, v in options.items() if not _same(v, reach_avoid.OPTIONS[k])}
    return d


def config_hash(config: ExperimentConfig) -> str:
    """Hash of everything that affects a run (:func:`hashed_fields`)."""
    return hashlib.sha256(json.dumps(hashed_fields(config), sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class RunKey:
    profile: str
    experiment: str
    seed: int

    def __str__(self) -> str:
        return f"{self.profile}/{self.experiment}/seed_{self.seed}"


def run_dir(data_dir: str, key: RunKey) -> str:
    return os.path.join(data_dir, key.profile, key.experiment, f"seed_{key.seed}")


def status(data_dir: str, key: RunKey, config: ExperimentConfig) -> str:
    """``done``, ``missing``, ``stale`` (trained with another config) or ``corrupt``."""
    path = run_dir(data_dir, key)
    if not os.path.isdir(path):
        return "missing"
    marker = os.path.join(path, DONE)
    if not os.path.exists(marker):
        return "corrupt"
    try:
        with open(marker) as f:
            done = json.load(f)
        with open(os.path.join(path, META)) as f:
            json.load(f)
    except (OSError, ValueError):
        return "corrupt"
    if any(not os.path.exists(os.path.join(path, name)) or not os.path.getsize(os.path.join(path, name)) for name in REQUIRED):
        return "corrupt"
    if done.get("config_hash") != config_hash(config):
        return "stale"
    if config.save_model and not os.path.exists(os.path.join(path, "model.zip")):
        return "corrupt"
    return "done"


def read_meta(path: str) -> dict[str, Any]:
    """The ``meta.json`` of the run folder ``path`` (a finished run: the caller has its status)."""
    with open(os.path.join(path, META)) as f:
        return json.load(f)


def atomic_write_text(path: str, text: str) -> None:
    """Write ``text`` so that a reader sees the old file or the whole new one, never a part (``kill -9`` included)."""
    tmp = f"{path}.{os.getpid()}.part"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_json(path: str, data: Any) -> None:
    """:func:`atomic_write_text` of ``data`` as JSON."""
    atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True))


def clean_temporaries(data_dir: str) -> list[str]:
    """Remove temporary directories that killed runs of this host left; returns what was removed.

    A temporary directory whose process still runs (another sweep) or that another host wrote
    (shared storage under Ray) is left alone.
    """
    removed: list[str] = []
    if not os.path.isdir(data_dir):
        return removed
    host = socket.gethostname()
    for root, dirs, _ in os.walk(data_dir):
        for d in list(dirs):
            if not (d.startswith(".seed_") and ".tmp-" in d):
                continue
            dirs.remove(d)
            owner, _, pid = d.split(".tmp-", 1)[1].rpartition("-")
            if owner != host or not pid.isdigit() or _alive(int(pid)):
                continue
            shutil.rmtree(os.path.join(root, d), ignore_errors=True)
            removed.append(os.path.join(root, d))
    return removed


def _alive(pid: int) -> bool:
    """Is process ``pid`` running? A zombie (killed, not yet reaped) is not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return True
