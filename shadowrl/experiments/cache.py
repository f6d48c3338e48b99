"""The results cache: one directory per (profile, experiment, seed) under ``data/``.

Layout: ``DATA/PROFILE/EXPERIMENT/seed_N/`` with ``eval.csv``, ``train.csv``, ``meta.json``,
``model.zip`` (only for experiments with ``save_model``) and the final marker ``DONE``.

A run trains into a sibling temporary directory, writes ``meta.json`` and ``DONE`` there, and is
then renamed into place in one ``os.replace``. So at any moment, ``kill -9`` included, a
directory under its final name is complete, and a temporary one never counts. A run counts as
done only if ``DONE`` holds the hash of the config it was trained with and its files parse.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Optional

from shadowrl.experiments.config import ExperimentConfig

DONE = "DONE"
META = "meta.json"
REQUIRED = ("eval.csv", "train.csv", META)
PACKAGES = ("shadowrl", "stable-baselines3", "gymnasium", "torch", "numpy", "pandas")


HASH_OMITTED_AT_DEFAULT = {
    "obs_rescale": False,
    "decision_rule": "threshold",
    "decision_map": "linear",
    "decision_noise": None,
    "decision_gradient": "plain",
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
}
"""Fields added after runs were shipped, left out of the hash at their default: a run made before the
field existed behaves exactly as one with the default, so its cache entry stays valid."""


def config_hash(config: ExperimentConfig) -> str:
    """Hash of everything that affects a run (its config without the seed list and description)."""
    d = config.to_dict()
    d.pop("seeds")
    d.pop("description")
    for name, default in HASH_OMITTED_AT_DEFAULT.items():
        if d.get(name) == default:
            d.pop(name)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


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
    if config.save_model and not os.path.exists(os.path.join(path, "model.zip")):
        return "corrupt"
    if done.get("config_hash") != config_hash(config):
        return "stale"
    return "done"


def _git_commit() -> Optional[str]:
    try:
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root, capture_output=True, text=True, timeout=10)
        if out.returncode != 0:
            return None
        return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def _versions() -> dict[str, str]:
    versions = {"python": sys.version.split()[0]}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def read_meta(path: str) -> dict[str, Any]:
    """The ``meta.json`` of the run folder ``path`` (a finished run: the caller has its status)."""
    with open(os.path.join(path, META)) as f:
        return json.load(f)


def _atomic_write_json(path: str, data: Any) -> None:
    tmp = f"{path}.{os.getpid()}.part"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, sort_keys=True)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def execute(data_dir: str, key: RunKey, config: ExperimentConfig, progress: Any = None, commit: Optional[str] = None) -> dict[str, Any]:
    """Train one run into a temporary directory, then move it into place atomically. Returns meta.

    ``commit`` is the git commit of the code that runs; a sweep passes the one it started from, since
    its workers keep the code they imported even if the checkout moves on.
    """
    from shadowrl.experiments.train import train_run

    final = run_dir(data_dir, key)
    parent = os.path.dirname(final)
    os.makedirs(parent, exist_ok=True)
    tmp = os.path.join(parent, f".{os.path.basename(final)}.tmp-{socket.gethostname()}-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    started = time.time()
    commit = commit or _git_commit()
    timing = train_run(config, key.seed, tmp, callback=progress)
    meta = {
        "run": str(key),
        "profile": key.profile,
        "experiment": key.experiment,
        "seed": key.seed,
        "config": config.to_dict(),
        "config_hash": config_hash(config),
        "versions": _versions(),
        "git_commit": commit,
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "cpu": platform.processor() or platform.machine(),
        "torch_threads": _torch_threads(),
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        **timing,
    }
    _atomic_write_json(os.path.join(tmp, META), meta)
    _atomic_write_json(os.path.join(tmp, DONE), {"config_hash": meta["config_hash"], "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    if os.path.exists(final):
        shutil.rmtree(final)
    os.replace(tmp, final)
    return meta


def _torch_threads() -> int:
    import torch

    return int(torch.get_num_threads())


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
