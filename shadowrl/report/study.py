"""What every study of the report shares: its done runs and their files, one row per seed at the final evaluation,
its progress and the command for what is missing, the k-of-n quorum, and when a switch counts as frozen. One place,
so that a study's document and its tests read the same rule."""

from __future__ import annotations

import functools
import math
import os
from typing import Callable, Iterable, Optional

import numpy as np
import pandas as pd

from shadowrl.columns import worse_than_baseline
from shadowrl.experiments import cache, profiles
from shadowrl.experiments.plan import plan

SEED_QUORUM = 0.8
"""A claim holds (or its opposite does) in at least this share of its seeds: 4 of 5 (``reproduction.Claim``)."""

STOPPED_DIR = "stopped"
"""Under ``data/<profile>/``: the training records of runs stopped early by a study's stopping rule, one
``<experiment>/seed_<n>/train.csv`` each (with its ``meta.json`` where one was written)."""

FROZEN_EVALS = 3
"""A switch is frozen when its test-set agent share is exactly 0 (or exactly 1) at each of its last three evaluations."""


def quorum(n: int) -> int:
    """The number of seeds, of ``n``, a claim needs: :data:`SEED_QUORUM` of them, rounded up (4 of 5)."""
    return math.ceil(SEED_QUORUM * n)


def frozen_at(agent_share: pd.Series) -> Optional[float]:
    """0 or 1 where the last :data:`FROZEN_EVALS` evaluations' agent shares (in time order) are all that value, else ``None``."""
    tail = agent_share.iloc[-FROZEN_EVALS:]
    frozen = len(tail) == FROZEN_EVALS and tail.iloc[0] in (0.0, 1.0) and bool((tail == tail.iloc[0]).all())
    return float(tail.iloc[0]) if frozen else None


def sweep_command(profile: str, experiments: Iterable[str] = (), data_dir: Optional[str] = None) -> str:
    """The runner's command that makes a profile's missing runs (the report never trains)."""
    experiments = list(experiments)
    return (
        f"python -m shadowrl sweep --profile {profile}"
        + (f" --data-dir {data_dir}" if data_dir else "")
        + (f" --experiments {' '.join(experiments)}" if experiments else "")
    )


def progress(profile: profiles.Profile, data_dir: str) -> tuple[int, int]:
    """A profile's done runs and its planned runs."""
    return len(done_runs(profile, data_dir)), profile.planned_runs()


def waiting(data_dir: str, *names: str, some: bool = False) -> str:
    """``""`` where each of the profiles ``names`` has its runs in ``data_dir``: every planned run, or, with ``some`` (a
    study that ended short of its plan by its own rule) or for a closed profile, any; a finished study's report reads
    them as they are. Else one paragraph per profile whose runs are not in: "`P`: k of n runs done; `COMMAND` resumes."."""
    lines = []
    for name in names:
        prof = profiles.load(name)
        done, total = progress(prof, data_dir)
        if done < total and not (done and (some or prof.closed)):
            lines.append(f"`{prof.name}`: {done} of {total} runs done; `{sweep_command(prof.name)}` resumes.")
    return "\n\n".join(lines)


def has_failure_signal(profile: str, experiment: str) -> bool:
    """Whether the experiment's task marks failed steps (Pendulum, Mountain Car and the CSTR do not), so a failure
    count means something there."""
    return profiles.load(profile).config(experiment).task_spec.outcomes.failure is not None


def runs_done(profile: profiles.Profile, data_dir: str, of: str = "") -> str:
    """The progress sentence: "N of M runs{of} are done", and "; make the rest with `COMMAND`" while any is missing."""
    done, total = progress(profile, data_dir)
    return f"{done} of {total} runs{of} are done" + ("" if done == total else f"; make the rest with `{sweep_command(profile.name)}`")


def done_runs(profile: profiles.Profile, data_dir: str, experiments: Optional[list[str]] = None) -> list[tuple[str, int, str]]:
    """``(experiment, seed, run folder)`` of every done run of a profile (or of ``experiments`` only), in the profile's order."""
    runs = plan(profile, experiments, data_dir)
    return [(run.key.experiment, run.key.seed, cache.run_dir(data_dir, run.key)) for run, state in runs if state == "done"]


def complete_experiments(profile: profiles.Profile, data_dir: str) -> list[str]:
    """The profile's experiments (variant runs by their full names) whose every planned seed is done, in its order: a
    study that reads an experiment only once all of it is in."""
    done = {(e, s) for e, s, _ in done_runs(profile, data_dir)}
    return [name for name in profile.names() if all((name, s) in done for s in profile.config(name).seeds)]


def stopped_runs(profile: str, data_dir: str) -> list[tuple[str, int, str]]:
    """``(experiment, seed, record folder)`` of every run of ``profile`` stopped early, by experiment, then folder name."""
    root = os.path.join(data_dir, profile, STOPPED_DIR)
    experiments = sorted(os.listdir(root)) if os.path.isdir(root) else []
    return [
        (e, int(seed.removeprefix("seed_")), os.path.join(root, e, seed)) for e in experiments for seed in sorted(os.listdir(os.path.join(root, e)))
    ]


def stopped_crashes(profile: str, data_dir: str) -> list[dict]:
    """Per run of ``profile`` stopped early: its steps and training episodes so far, its crashed training episodes and
    π^b's from the same starts so far (a study's stopping rule compares the two)."""
    rows = []
    for experiment, seed, folder in stopped_runs(profile, data_dir):
        record = pd.read_csv(os.path.join(folder, "train.csv"))
        rows.append(
            {
                "experiment": experiment,
                "seed": seed,
                "timesteps": int(record.timesteps.max()),
                "train_episodes": len(record),
                "train_crashes": int((record.collisions > 0).sum()),
                "baseline_train_crashes": int((record.baseline_collisions > 0).sum()),
            }
        )
    return rows


@functools.lru_cache(maxsize=None)
def _read(path: str, modified: float) -> pd.DataFrame:
    return pd.read_csv(path)


def run_file(run_dir: str, name: str) -> pd.DataFrame:
    """A done run's ``eval.csv`` or ``train.csv``, read once per process however many studies ask (a copy: callers may
    change it). A done run's files do not change; the modification time keys the cache all the same."""
    path = os.path.join(run_dir, name)
    return _read(path, os.path.getmtime(path)).copy()


def eval_rows(profile: profiles.Profile, data_dir: str, experiments: Optional[list[str]] = None) -> pd.DataFrame:
    """Every ``eval.csv`` row of a profile's done runs (of ``experiments`` only, if given), with ``variant`` (None for a
    plain experiment), ``experiment`` (a variant's run under its experiment's name) and ``seed`` added; one at least."""
    frames = []
    for name, seed, path in done_runs(profile, data_dir, experiments):
        experiment, variant = profile.split(name)
        frames.append(run_file(path, "eval.csv").assign(variant=variant, experiment=experiment, seed=seed))
    return pd.concat(frames, ignore_index=True)


FINAL_NUMBERS = {"return": "return_mean", "return_std": "return_std", "success_rate": "goal_rate", "failure_rate": "collision_rate"}
"""What :func:`final_rows` reads of both the deployed policy and π^b at the final evaluation: its name there, the column of ``eval.csv``."""


def final_rows(profile: str, data_dir: str, deployed: Callable[[str], str], experiments: Optional[Iterable[str]] = None) -> pd.DataFrame:
    """One row per done run (of ``experiments`` only, if given): the deployed policy's (``deployed(experiment)``:
    ``"combined"`` or ``"agent"``) and π^b's numbers at the final test-set evaluation, and the training record against
    π^b from the same starts. Success and failure are the task's own (``goal_rate``, ``collision_rate`` in the files);
    ``baseline_train_failures`` is None where the runs predate π^b's counterfactual failures."""
    rows = []
    for experiment, seed, path in done_runs(profiles.load(profile), data_dir, None if experiments is None else list(experiments)):
        ev, tr = run_file(path, "eval.csv"), run_file(path, "train.csv")
        final = ev[ev.timesteps == ev.timesteps.max()].set_index("policy")
        mine, base = final.loc[deployed(experiment)], final.loc["baseline"]
        rows.append(
            {
                "experiment": experiment,
                "seed": seed,
                "timesteps": int(final.timesteps.iloc[0]),
                "episodes": float(mine.episodes),
                **{name: float(mine[column]) for name, column in FINAL_NUMBERS.items()},
                "agent_share": float(mine.agent_share),
                **{f"baseline_{name}": float(base[column]) for name, column in FINAL_NUMBERS.items()},
                "train_episodes": len(tr),
                "train_failures": int((tr.collisions > 0).sum()),
                "baseline_train_failures": int((tr.baseline_collisions > 0).sum()) if "baseline_collisions" in tr else None,
                "cumulative_regret": float(tr.cumulative_regret.iloc[-1]) if len(tr) else float("nan"),
                "regret_per_episode": float(tr.regret.mean()) if len(tr) else float("nan"),
                "worse_than_baseline": float(worse_than_baseline(tr.regret, tr.baseline_return).mean()) if len(tr) else float("nan"),
                "baseline_counterfactual_return": float(tr.baseline_return.mean()) if len(tr) else float("nan"),
            }
        )
    return pd.DataFrame(rows)


def mean_gap(rows: pd.DataFrame) -> tuple[pd.Series, pd.Series]:
    """:func:`final_rows`' π^c − π^b at the final evaluation and its standard error from the two means' spreads (for
    tasks whose runs store no per-episode outcomes to pair)."""
    gap = rows["return"] - rows.baseline_return
    return gap, np.sqrt((rows.return_std**2 + rows.baseline_return_std**2) / rows.episodes)


STUDY_DIR = "reproduction"
"""Beside the profile's report (:func:`report_path`): one generated file per study, ``reproduction/NAME.md``."""

REPORT_BODY = "reproduction_body.md"
"""Under ``figures/tables/``: REPRODUCTION.md as notebook 08 wrote it, its summary block empty until the main job's last step."""

STUDY_HEADER = """Generated by `make figures` with REPRODUCTION.md (profile `{profile}`), from `data/`; do not edit by hand.
Back to the [reproduction report](../REPRODUCTION.md).

"""


def report_path(profile: str, figures_dir: str) -> str:
    """Where the report goes: beside ``figures_dir`` for the shipped profile (``figures/`` -> the repository's
    ``REPRODUCTION.md``), inside it for any other (``figures/quick/REPRODUCTION.md``), so no profile
    overwrites the shipped report."""
    if profiles.load(profile).name == profiles.SHIPPED_PROFILE:
        return os.path.join(os.path.dirname(os.path.abspath(figures_dir)), "REPRODUCTION.md")
    return os.path.join(figures_dir, "REPRODUCTION.md")


def as_document(header: str, section: str) -> str:
    """A report section as a file of its own: its ``##`` title becomes the file's ``#`` title, above the header."""
    section = section.lstrip("\n")
    if section.startswith("## "):
        section = "# " + section[3:]
    title, _, body = section.partition("\n")
    return f"{title}\n\n{header}{body.lstrip(chr(10))}"


def write_study_files(folder: str, studies: dict[str, str]) -> None:
    """One Markdown file per study, ``folder/NAME.md``."""
    os.makedirs(folder, exist_ok=True)
    for name, text in studies.items():
        with open(os.path.join(folder, f"{name}.md"), "w") as f:
            f.write(text.rstrip() + "\n")


def write_study_file(profile: str, figures_dir: str, name: str, section: str) -> None:
    """``section`` (its ``##`` title first) as ``reproduction/NAME.md`` beside the profile's report: a study whose notebook
    computes it writes its own file, so the report's notebook does not compute it again."""
    folder = os.path.join(os.path.dirname(report_path(profile, figures_dir)), STUDY_DIR)
    write_study_files(folder, {name: as_document(STUDY_HEADER.format(profile=profiles.load(profile).name), section)})
