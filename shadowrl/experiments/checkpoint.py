"""A run's training state saved between rollouts, so that a run longer than a session resumes where it stopped and
ends with the same files, byte for byte, as one that ran through.

What is saved, with cloudpickle: the SB3 model with its training env (mid-episode included) and replay buffer, the
run's own callbacks (their counters and caches, not their open files or SB3's references), the global random
generators (torch, numpy, Python: the replay buffer samples from numpy's, the target noise from torch's), the length
of each CSV written so far, and where the run's code and machine came from. It is saved at the start of a rollout,
after the previous update: the point where SB3's ``learn`` loop begins an iteration, so a resumed ``learn`` continues
the same loop. Rows written after the last checkpoint are cut off on resume and written again, identically.

A checkpoint lives beside the run's folder (``data/<profile>/<experiment>/.seed_<n>.resume/``) and is removed when
the run lands. Git ignores the saves made while a run trains; the one a run pauses at, at the end of a session, is
committed (``scripts/commit_runs.sh --checkpoints``), since a later session starts from a fresh checkout (decision 0049).
So it is kept small: the replay buffer is saved only as far as it is filled, its next observations only where they
are not the following row's observation (an episode's end), and the whole gzip-compressed. One written by other code,
another config, another CPU model or other package versions is not resumed: its run starts again (rounding differs
across machines, decision 0012).
"""

from __future__ import annotations

import ast
import gzip
import hashlib
import json
import os
import random
import shutil
import socket
import time
from typing import Any, Optional, Sequence

import cloudpickle
import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl.experiments.cache import atomic_write_json, config_hash
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.machine import cpu_model

STATE_FILE, INFO_FILE = "checkpoint.pkl.gz", "checkpoint.json"
RESUME_SUFFIX = ".resume"
EVERY_S = 600.0
"""Save at most this often (a kill loses at most this much training); a save takes a few seconds at 10⁶ transitions."""

SB3_REFERENCES = ("model", "training_env", "logger", "parent", "locals", "globals")
"""What ``init_callback`` and ``update_locals`` set on a callback: set again when the resumed run starts."""


class RunPaused(Exception):
    """Training stopped at its stop time, after saving a checkpoint; the same command resumes it."""


def resume_dir(run_dir: str) -> str:
    """``data/P/E/.seed_N.resume`` for the run folder ``data/P/E/seed_N``."""
    parent, name = os.path.split(run_dir)
    return os.path.join(parent, f".{name}{RESUME_SUFFIX}")


def read_info(run_dir: str) -> Optional[dict[str, Any]]:
    """The small record beside a run's checkpoint (its step, fingerprint and segments), or ``None`` if there is none."""
    try:
        with open(os.path.join(resume_dir(run_dir), INFO_FILE)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _random_state() -> dict[str, Any]:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def _set_random_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def _transient(callback: BaseCallback) -> tuple[str, ...]:
    return SB3_REFERENCES + tuple(getattr(callback, "checkpoint_transient", ()))


def _compact(buffer: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Replace the replay buffer's full-size arrays by the rows written, and its next observations by the rows where
    they are not the next row's observation. Returns the full arrays (to put back after the save) and the record
    :func:`_expand` rebuilds them from, bit for bit."""
    size = int(buffer.buffer_size)
    rows = size if buffer.full else int(buffer.pos)
    full = {k: v for k, v in vars(buffer).items() if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == size}
    record: dict[str, Any] = {"size": size, "rows": rows, "dtypes": {k: (v.dtype, v.shape) for k, v in full.items()}, "next": None}
    nxt, obs = full.get("next_observations"), full.get("observations")
    if nxt is not None and obs is not None and nxt.dtype == obs.dtype and nxt.dtype.itemsize in (4, 8):
        bits = np.dtype(f"u{nxt.dtype.itemsize}")
        following = np.roll(obs, -1, axis=0)[:rows]
        differs = (nxt[:rows].view(bits) != following.view(bits)).reshape(rows, -1).any(axis=1)
        record["next"] = (np.flatnonzero(differs), nxt[:rows][differs])
    for name, array in full.items():
        setattr(buffer, name, None if name == "next_observations" and record["next"] is not None else array[:rows])
    return full, record


def _expand(buffer: Any, record: dict[str, Any]) -> None:
    """The inverse of :func:`_compact`: full-size arrays, zeros past the rows written, as SB3 allocates them."""
    rows = record["rows"]
    for name, (dtype, shape) in record["dtypes"].items():
        full = np.zeros(shape, dtype=dtype)
        if name == "next_observations" and record["next"] is not None:
            full[:rows] = np.roll(buffer.observations, -1, axis=0)[:rows]
            where, values = record["next"]
            full[where] = values
        else:
            full[:rows] = getattr(buffer, name)
        setattr(buffer, name, full)


def save(
    directory: str,
    model: BaseAlgorithm,
    callbacks: Sequence[BaseCallback],
    csv_dir: str,
    csv_files: Sequence[str],
    info: dict[str, Any],
) -> None:
    """Write the checkpoint into ``directory``: its files under names of their step, then ``checkpoint.json``, which
    names them, atomically; then remove the files it no longer names. A kill at any point leaves a whole checkpoint."""
    os.makedirs(directory, exist_ok=True)
    step = int(model.num_timesteps)
    files = {}
    for name in csv_files:
        path = os.path.join(csv_dir, name)
        if os.path.exists(path):
            copy = f"{step}-{name}"
            shutil.copyfile(path, os.path.join(directory, copy))
            files[name] = [copy, os.path.getsize(os.path.join(directory, copy))]
    held = [{k: cb.__dict__.pop(k) for k in _transient(cb) if k in cb.__dict__} for cb in callbacks]
    logger = model.__dict__.pop("_logger", None)
    state_file = f"{step}-{STATE_FILE}"
    buffer = getattr(model, "replay_buffer", None)
    full, record = _compact(buffer) if buffer is not None else ({}, None)
    try:
        with open(os.path.join(directory, state_file), "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", compresslevel=6, mtime=0) as f:
            cloudpickle.dump({"model": model, "callbacks": list(callbacks), "random": _random_state(), "buffer": record}, f)
            f.close()
            raw.flush()
            os.fsync(raw.fileno())
    finally:
        for name, array in full.items():
            setattr(buffer, name, array)
        model.__dict__["_logger"] = logger
        for cb, attrs in zip(callbacks, held):
            cb.__dict__.update(attrs)
    atomic_write_json(os.path.join(directory, INFO_FILE), {**info, "steps": step, "state": state_file, "csv": files})
    named = {INFO_FILE, state_file, *(copy for copy, _ in files.values())}
    for name in os.listdir(directory):
        if name not in named:
            os.remove(os.path.join(directory, name))


def load(directory: str, csv_dir: str) -> tuple[BaseAlgorithm, list[BaseCallback], dict[str, Any]]:
    """The model, the callbacks (each marked ``resumed``, its ``csv_path`` moved into ``csv_dir``) and the info of the
    checkpoint in ``directory``, with the CSVs copied into ``csv_dir`` as they were at the save, and the random
    generators set as they were."""
    with open(os.path.join(directory, INFO_FILE)) as f:
        info = json.load(f)
    with gzip.open(os.path.join(directory, info["state"]), "rb") as f:
        state = cloudpickle.load(f)
    if state["buffer"] is not None:
        _expand(state["model"].replay_buffer, state["buffer"])
    os.makedirs(csv_dir, exist_ok=True)
    for name, (copy, length) in info["csv"].items():
        if os.path.getsize(os.path.join(directory, copy)) != length:
            raise ValueError(f"checkpoint {directory}: {copy} is not the {length} bytes its record names")
        shutil.copyfile(os.path.join(directory, copy), os.path.join(csv_dir, name))
    for cb in state["callbacks"]:
        cb.resumed = True
        if getattr(cb, "csv_path", None):  # each part of a run trains in a folder of its own
            cb.csv_path = os.path.join(csv_dir, os.path.basename(cb.csv_path))
    _set_random_state(state["random"])
    return state["model"], state["callbacks"], info


ORCHESTRATION = ("report", "cli.py", "notebooks.py", "__main__.py", os.path.join("experiments", "sweep.py"), os.path.join("experiments", "plan.py"))
"""Package paths that schedule, display or report runs and never reach a run's numbers: left out of :func:`code_hash`."""


def code_hash(root: Optional[str] = None) -> str:
    """A hash of the code a run executes: the package's modules but :data:`ORCHESTRATION`, each as its syntax tree
    without docstrings, so that a comment, a docstring or a reformatting keeps a checkpoint valid and any change to
    what runs does not. ``root``: the package's folder (default: this one's)."""
    root = root or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    digest = hashlib.sha256()
    for folder, dirs, files in os.walk(root):  # dirs sorted in place, so the walk has one order
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and os.path.relpath(os.path.join(folder, d), root) not in ORCHESTRATION)
        for name in sorted(f for f in files if f.endswith(".py")):
            path = os.path.join(folder, name)
            if os.path.relpath(path, root) in ORCHESTRATION:
                continue
            with open(path) as f:
                tree = ast.parse(f.read())
            for node in ast.walk(tree):  # every bare string statement: docstrings, and those documenting a name
                body = getattr(node, "body", None)
                if isinstance(body, list):
                    kept = [s for s in body if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant) and isinstance(s.value.value, str))]
                    node.body = kept or [ast.Pass()]  # type: ignore[attr-defined]
            digest.update(os.path.relpath(path, root).encode() + ast.dump(tree).encode())
    return digest.hexdigest()[:16]


def machine() -> dict[str, str]:
    """Where a part of a run trained."""
    return {"host": socket.gethostname(), "cpu_model": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability()}


def fingerprint(config: ExperimentConfig) -> dict[str, Any]:
    """What must be the same for a checkpoint to resume: the config, the code, the CPU's kernels and the packages."""
    from importlib import metadata

    versions = {name: metadata.version(name) for name in ("stable-baselines3", "gymnasium", "torch", "numpy", "cloudpickle")}
    return {
        "config_hash": config_hash(config),
        "code": code_hash(),
        "cpu_model": cpu_model(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "versions": versions,
    }


def matches(directory: str, expected: dict[str, Any]) -> bool:
    """Is there a whole checkpoint in ``directory`` written under ``expected`` (:func:`fingerprint`)?"""
    try:
        with open(os.path.join(directory, INFO_FILE)) as f:
            info = json.load(f)
    except (OSError, ValueError):
        return False
    return info.get("fingerprint") == expected and os.path.exists(os.path.join(directory, info.get("state", STATE_FILE)))


class Checkpointer(BaseCallback):
    """At the start of each rollout: save a checkpoint if ``every_s`` have passed since the last one, and at
    ``stop_at`` (epoch seconds) save one and raise :class:`RunPaused`. Saving reads the state and changes nothing,
    so a run's numbers do not depend on when, or whether, it was saved. ``segments``: the earlier parts of the run
    (where each trained, to which step, for how long); ``segment`` is this part's, completed at each save."""

    def __init__(
        self,
        directory: str,
        callbacks: Sequence[BaseCallback],
        csv_dir: str,
        csv_files: Sequence[str],
        fingerprint: dict[str, Any],
        segments: Sequence[dict[str, Any]],
        segment: dict[str, Any],
        every_s: float = EVERY_S,
        stop_at: Optional[float] = None,
    ) -> None:
        super().__init__()
        self.directory, self.callbacks, self.csv_dir, self.csv_files = directory, list(callbacks), csv_dir, tuple(csv_files)
        self.fingerprint, self.segments, self.segment = fingerprint, list(segments), segment
        self.every_s, self.stop_at = float(every_s), stop_at
        self._start = self._last_save = self.clock()

    clock = staticmethod(time.time)
    """The wall clock the saves and the stop follow (a test steps its own)."""

    def _on_rollout_start(self) -> None:
        now = self.clock()
        stop = self.stop_at is not None and now >= self.stop_at
        if stop or now - self._last_save >= self.every_s:
            part = {**self.segment, "to_step": int(self.num_timesteps), "wall_time_s": now - self._start}
            info = {"fingerprint": self.fingerprint, "segments": self.segments + [part]}
            save(self.directory, self.model, self.callbacks, self.csv_dir, self.csv_files, info)
            self._last_save = self.clock()
        if stop:
            raise RunPaused(f"paused at step {self.num_timesteps:,} (checkpoint in {self.directory}); the same command resumes it")

    def _on_step(self) -> bool:
        return True
