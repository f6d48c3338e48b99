"""Saved models, and their evaluations shipped as data next to them.

Evaluating a saved model runs its networks on a test set. Where the critic's two Q-values nearly tie, a
different CPU, thread count or batch shape can round the comparison the other way, so the same model gave
0.545 on one machine and 0.546 on another (decision 0020 (docs/decisions/0020-saved-model-evaluations-are-data.md)).
So each evaluation is computed once, with one torch thread, and kept in the run's folder
(``data/PROFILE/EXPERIMENT/seed_N/evaluations/KIND.csv``), one row per key. The key is everything its
numbers depend on: the model file's bytes, the run's config hash, the evaluation's own arguments, and
:data:`EVALUATION_VERSION`. A committed number therefore comes from a committed file, on any machine; an
evaluation that is not there yet is computed and added (a new row; no row is ever changed).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import warnings
from typing import Any, Callable, Optional

import numpy as np
import pandas as pd

from shadowrl.columns import worse_than_baseline
from shadowrl.evaluation import EpisodeResults, ScenarioEvaluator, make_test_set
from shadowrl.experiments import profiles
from shadowrl.experiments.cache import RunKey, config_hash, run_dir
from shadowrl.experiments.runfiles import MODEL_FILE, env_factory, model_class, task_baseline
from shadowrl.shadow.combined import CombinedPolicy
from shadowrl.shadow.earned import deploys_earned

EVALUATIONS_DIR = "evaluations"
EVALUATION_VERSION = 2
"""Part of every key: raise it when a change to the evaluation code changes what an evaluation computes,
so that every stored evaluation is computed again. 2: the decision map's baseline runs in the env itself."""


def load_model(profile: str, experiment: str, seed: int, data_dir: str):
    """The saved model of a finished run (experiments with ``save_model``) and the run's config."""
    prof = profiles.load(profile)
    config = prof.config(experiment)
    if not config.save_model:
        raise ValueError(f"experiment {experiment!r} does not keep its model (save_model is false)")
    path = os.path.join(run_dir(data_dir, RunKey(prof.name, experiment, seed)), MODEL_FILE)
    # The saved baseline is a pickle by module path, which moves with the code (the go-to-goal baseline left
    # shadowrl.controllers for the reach-avoid task): the task's own baseline stands in for it.
    return model_class(config).load(path, device="cpu", custom_objects={"baseline": task_baseline(config)}), config


def evaluate_combined(
    profile: str,
    experiment: str,
    seed: int,
    data_dir: str,
    test_seed_offset: int,
    policy_of: Callable[[Any], CombinedPolicy] = CombinedPolicy,
    episodes: Optional[int] = None,
    by_episode: bool = False,
) -> tuple[Any, Any, Any]:
    """π^c and π^b of a run's saved model on the test set drawn from ``test_seed_offset``: ``(model, π^c summary, π^b summary)``,
    or with ``by_episode`` each policy's :class:`EpisodeResults`, in the test set's order (π^c's i-th episode and π^b's
    start from the same reset).

    ``policy_of(model)`` builds the deployed policy, where an evaluation-time change (a margin, a threshold η) goes.
    ``episodes``: the test set's size (default: the run's own, ``test_episodes``), so any shipped π^c can be judged
    again on any test set without training."""
    config = profiles.load(profile).config(experiment)
    if episodes is None:
        episodes = config.test_episodes
    elif isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive integer (the test set's size), got {episodes!r}")
    env_fn = env_factory(config)
    evaluator = ScenarioEvaluator(env_fn, make_test_set(env_fn, episodes, seed_offset=test_seed_offset), config.task_spec.outcomes)
    try:
        model, _ = load_model(profile, experiment, seed, data_dir)
        policy = policy_of(model)
        # a gated learner deploys what it earned (its promoted snapshot, else π^b), not its live switch
        deployed = model.combined if policy_of is CombinedPolicy and deploys_earned(model) else policy.predict
        combined, baseline = evaluator.run(deployed), evaluator.run(policy.baseline_policy())
    finally:
        evaluator.close()
    return (model, combined, baseline) if by_episode else (model, combined.summary(), baseline.summary())


PAIRED_COLUMNS = (
    "episodes", "combined_return", "baseline_return", "return_difference", "return_difference_se", "episodes_agent_acted",
    "episodes_better", "episodes_worse", "crashes_avoided", "crashes_added",
)  # fmt: skip
"""The numbers of a paired test (:func:`paired_numbers`)."""


def paired_numbers(combined: EpisodeResults, baseline: EpisodeResults) -> dict[str, float]:
    """π^c against π^b start by start: the mean return difference and its standard error over the test starts,
    how many episodes the agent acted in at all, came out better or worse (beyond float noise, as
    :func:`shadowrl.columns.worse_than_baseline`), and whose collision outcome flipped either way.

    Why paired: both policies fly the same starts in the same noise, so where π^c hands the agent a few steps most
    episodes are π^b's own, and the difference's standard error can be far below either return's spread."""
    if len(combined.returns) != len(baseline.returns):
        raise ValueError(
            f"the two policies ran {len(combined.returns)} and {len(baseline.returns)} test episodes; a paired test needs the same starts"
        )
    n = len(combined.returns)
    difference = combined.returns - baseline.returns
    crashed_c, crashed_b = combined.collisions > 0, baseline.collisions > 0
    return {
        "episodes": float(n),
        "combined_return": float(np.mean(combined.returns)),
        "baseline_return": float(np.mean(baseline.returns)),
        "return_difference": float(np.mean(difference)),
        "return_difference_se": float(np.std(difference, ddof=1) / np.sqrt(n)) if n > 1 else float("nan"),
        "episodes_agent_acted": float(np.sum(combined.agent_steps > 0)),
        "episodes_better": float(np.sum(worse_than_baseline(difference, baseline.returns))),  # a gain beyond the same noise
        "episodes_worse": float(np.sum(worse_than_baseline(-difference, baseline.returns))),
        "crashes_avoided": float(np.sum(crashed_b & ~crashed_c)),
        "crashes_added": float(np.sum(crashed_c & ~crashed_b)),
    }


def paired_test(profile: str, experiment: str, seed: int, data_dir: str) -> dict[str, float]:
    """The saved π^c against π^b on the run's own test set, start by start (:func:`paired_numbers`), stored in the
    run's folder as ``evaluations/paired_test.csv``. Its π^c return can differ from ``eval.csv``'s final row in the
    last digits: a re-evaluation rounds near-ties of the switch on this machine (see the module's docstring)."""
    config = profiles.load(profile).config(experiment)
    arguments = {"test_seed_offset": int(config.test_seed_offset), "episodes": int(config.test_episodes)}

    def compute() -> dict[str, float]:
        _, combined, baseline = evaluate_combined(profile, experiment, seed, data_dir, config.test_seed_offset, by_episode=True)
        return paired_numbers(combined, baseline)

    row = stored_evaluation(profile, experiment, seed, data_dir, "paired_test", arguments, compute)
    return {k: float(row[k]) for k in PAIRED_COLUMNS}


def _sha256(path: str) -> str:
    """The file's SHA-256, hashed once per version of the file (path, size and mtime) in a process."""
    stat = os.stat(path)
    return _sha256_of(os.path.abspath(path), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=1024)
def _sha256_of(path: str, size: int, mtime_ns: int) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


READ_ONLY_ENV = "SHADOWRL_READONLY_DATA"
"""A folder (``os.pathsep``-separated list) whose stored evaluations are read but never added to: the test
suite sets it to the repository's ``data/``, so a test never changes a shipped file."""


def _read_only(folder: str) -> bool:
    roots = [os.path.abspath(p) for p in os.environ.get(READ_ONLY_ENV, "").split(os.pathsep) if p]
    return any(os.path.commonpath([os.path.abspath(folder), root]) == root for root in roots)


def _one_thread(compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """``compute()`` with one torch thread, as the sweeps train (and its rounding on this machine is the stored one)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return compute()
    finally:
        torch.set_num_threads(threads)


def stored_evaluation(
    profile: str, experiment: str, seed: int, data_dir: str, kind: str, arguments: dict[str, Any], compute: Callable[[], dict[str, Any]]
) -> dict[str, Any]:
    """One evaluation of the run's saved model: the stored row if its key is there, else ``compute()``'s row of numbers,
    stored. ``arguments`` are the evaluation's own inputs (test set, margin, grid...), JSON values, and make the key
    with the model's bytes, the config hash and :data:`EVALUATION_VERSION`."""
    prof = profiles.load(profile)
    config = prof.config(experiment)
    folder = run_dir(data_dir, RunKey(prof.name, experiment, seed))
    identity = {"model_sha256": _sha256(os.path.join(folder, MODEL_FILE)), "config_hash": config_hash(config)}
    return _stored_row(os.path.join(folder, EVALUATIONS_DIR, f"{kind}.csv"), kind, identity, arguments, compute)


BASELINE_EVALUATIONS = "baseline_evaluations"
"""Below the data directory: ``TASK.csv``, π^b's evaluations on a task's test sets (:func:`stored_baseline_evaluation`)."""


def stored_baseline_evaluation(
    task: str, controller: str, arguments: dict[str, Any], compute: Callable[[], dict[str, Any]], data_dir: str
) -> dict[str, Any]:
    """π^b's evaluation on one test set, computed once and kept as data (``data/baseline_evaluations/TASK.csv``), as a
    saved model's is: several documents read it, and the main job computed it once per notebook. ``controller`` (the
    baseline's ``repr``) and ``arguments`` (task options, test set) make its key with :data:`EVALUATION_VERSION`."""
    path = os.path.join(data_dir, BASELINE_EVALUATIONS, f"{task}.csv")
    return _stored_row(path, "baseline", {"task": task, "controller": controller}, arguments, compute)


def _stored_row(path: str, kind: str, identity: dict[str, str], arguments: dict[str, Any], compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """The row of ``path`` whose key (kind, :data:`EVALUATION_VERSION`, ``identity``, ``arguments``) matches, or
    ``compute()``'s numbers added as a new row (never changing one), atomically."""
    key_fields = {"kind": kind, "version": EVALUATION_VERSION, **identity, **arguments}
    key = hashlib.sha256(json.dumps(key_fields, sort_keys=True).encode()).hexdigest()[:16]
    stored = pd.read_csv(path, dtype={"key": str}) if os.path.exists(path) else pd.DataFrame()
    if len(stored) and (stored.key == key).any():
        return stored[stored.key == key].iloc[0].to_dict()
    folder = os.path.dirname(path)
    numbers = _one_thread(compute)
    if _read_only(folder):
        warnings.warn(f"{path}: no stored evaluation {kind} {arguments}; computed here and not stored ({READ_ONLY_ENV} covers {folder})")
        return {"key": key, **arguments, **numbers}
    row = {
        "key": key,
        **{k: json.dumps(v) if isinstance(v, (list, dict, tuple)) else v for k, v in arguments.items()},
        **identity,
        "version": EVALUATION_VERSION,
        **numbers,
    }
    table = pd.concat([stored, pd.DataFrame([row])], ignore_index=True)
    os.makedirs(folder, exist_ok=True)
    tmp = f"{path}.{os.getpid()}.part"
    table.to_csv(tmp, index=False)
    os.replace(tmp, path)  # atomic: a reader sees the old file or the new one, never a part
    fresh = pd.read_csv(path, dtype={"key": str})
    return fresh[fresh.key == key].iloc[0].to_dict()  # the numbers as every later call reads them, to the digit
