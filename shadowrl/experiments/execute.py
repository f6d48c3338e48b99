"""Train one run into the results cache, atomically, with its provenance (``meta.json``): the runner's unit of work.

A run trains into a sibling temporary directory, writes ``meta.json`` and ``DONE`` there, and is then renamed
into place in one ``os.replace``; so a directory under its final name is complete (:mod:`shadowrl.experiments.cache`).
"""

from __future__ import annotations

import os
import platform
import shutil
import socket
import subprocess
import sys
import time
from importlib import metadata
from typing import Any, Optional

from shadowrl.experiments.cache import (
    DONE,
    META,
    RunKey,
    atomic_write_json,
    config_hash,
    run_dir,
)
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.counterfactual import METHOD, METHOD_KEY
from shadowrl.experiments.machine import cpu_model

PACKAGES = ("shadowrl", "stable-baselines3", "gymnasium", "torch", "numpy", "pandas")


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


def execute(
    data_dir: str, key: RunKey, config: ExperimentConfig, progress: Any = None, commit: Optional[str] = None, stop_at: Optional[float] = None
) -> dict[str, Any]:
    """Train one run into a temporary directory, then move it into place atomically. Returns meta.

    ``commit`` is the git commit of the code that runs; a sweep passes the one it started from, since
    its workers keep the code they imported even if the checkout moves on. The run saves its training state every
    few minutes beside its folder and resumes from it (:mod:`shadowrl.experiments.checkpoint`), so a killed or
    paused run loses at most that much; at ``stop_at`` (epoch seconds) it pauses: ``{"paused": message}`` comes
    back and nothing lands.
    """
    from shadowrl.experiments.checkpoint import RunPaused, resume_dir
    from shadowrl.experiments.train import train_run

    final = run_dir(data_dir, key)
    parent = os.path.dirname(final)
    os.makedirs(parent, exist_ok=True)
    tmp = os.path.join(parent, f".{os.path.basename(final)}.tmp-{socket.gethostname()}-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    started = time.time()
    commit = commit or _git_commit()
    try:
        timing = train_run(config, key.seed, tmp, callback=progress, checkpoint_dir=resume_dir(final), stop_at=stop_at)
    except RunPaused as paused:
        shutil.rmtree(tmp, ignore_errors=True)
        return {"paused": str(paused)}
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
        **_cpu_kernels(),
        "torch_threads": _torch_threads(),
        METHOD_KEY: METHOD,
        # a resumed run started with its first part (its parts: ``segments``, from the timing)
        "started_utc": timing["segments"][0]["started_utc"] if "segments" in timing else time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        **timing,
    }
    atomic_write_json(os.path.join(tmp, META), meta)
    atomic_write_json(
        os.path.join(tmp, DONE), {"config_hash": meta["config_hash"], "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    )
    if os.path.exists(final):
        shutil.rmtree(final)
    os.replace(tmp, final)
    shutil.rmtree(resume_dir(final), ignore_errors=True)
    return meta


def _cpu_kernels() -> dict[str, str]:
    """The CPU model and the vector kernels torch picked on it. Float rounding follows them: the same seed and
    code gave the same numbers on one machine, and differed from the 10th digit of the first evaluation on a
    machine whose kernels differ (decision 0012 (docs/decisions/0012-confirming-the-chosen-variant.md), 2026-12-18)."""
    import torch

    return {"cpu_model": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability()}


def _torch_threads() -> int:
    import torch

    return int(torch.get_num_threads())
