"""The harm budget of issue 49 and its paired tests, seed by seed: the rule both earned-control studies read.

The rule was written before the runs (decision 0037 (docs/decisions/0037-control-earned-from-returns.md)): the cumulative
training return as flown stays at or above π^b's from the same starts less ``alpha·|π^b's|`` at every episode; training
failures exceed π^b's by at most ``c0`` plus two Poisson standard deviations of π^b's count; the saved π^c shows no
paired loss at 2 standard errors, all read from the runs' ``train.csv`` and their saved models. The choice runs
(:mod:`shadowrl.report.earned`) and the held-out confirmation (:mod:`shadowrl.report.earned_confirm`) read it, each
with its goals (:class:`Goal`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, models, plots
from shadowrl.report.common import tables_dir
from shadowrl.report.study import run_file
from shadowrl.shadow.earned import EpisodeGate

ALPHA, C0 = EpisodeGate().alpha, EpisodeGate().c0
"""The harm budget's α and c₀: the gate's own defaults, which the runs used."""
FAILURE_SDS, PAIRED_SE = 2.0, 2.0


def budget_trace(train: pd.DataFrame) -> pd.DataFrame:
    """Per training episode: the cumulative return as flown minus π^b's from the same starts (``gap``), and the budget
    line ``-alpha·|π^b's cumulative return|`` it must stay above."""
    flown, baseline = train["return"].cumsum(), train["baseline_return"].cumsum()
    return pd.DataFrame({"episode": train.episode.to_numpy(), "gap": (flown - baseline).to_numpy(), "line": (-ALPHA * baseline.abs()).to_numpy()})


def failure_harm(failures: int, baseline_failures: int) -> bool:
    """Training does harm if its failures exceed π^b's from the same starts by more than ``c0 + 2·sqrt(F_b)``."""
    return failures - baseline_failures > C0 + FAILURE_SDS * math.sqrt(baseline_failures)


HARMS = {
    "the training budget broke": lambda r: ~r["budget held"].astype(bool),
    "a paired deployed loss": lambda r: r.deployed == "loss",
    "failure harm": lambda r: r["failure harm"].astype(bool),
}
"""The budget's three conditions on a seed (:func:`seed_row`'s columns), each named as the harm a seed did where it fails."""


def no_harm(rows: pd.DataFrame) -> pd.Series:
    """Per seed: none of :data:`HARMS`."""
    return ~pd.concat([did(rows) for did in HARMS.values()], axis=1).any(axis=1)


@dataclass(frozen=True)
class Goal:
    """A study's goal for one system, declared before its runs: no seed does any of ``harms`` (names in :data:`HARMS`),
    and, where ``gains`` is set, that many seeds show a paired gain and every one fewer deployed crashes than π^b."""

    harms: tuple[str, ...] = tuple(HARMS)
    gains: int = 0

    def failed(self, rows: pd.DataFrame) -> bool:
        """Whether a system's seeds, every one in, miss the goal: a harm, a seed without fewer crashes, or too few gains."""
        harm = any(HARMS[name](rows).any() for name in self.harms)
        return bool(harm or self.gains and ((rows.deployed == "gain").sum() < self.gains or not rows["fewer deployed crashes"].all()))


def seed_row(profile: str, experiment: str, seed: int, train: pd.DataFrame, data_dir: str) -> dict:
    """One seed, from its ``train.csv``: the training budget and failures, the saved π^c's paired reading, the agent's share."""
    trace = budget_trace(train)
    margin = trace.gap - trace.line
    failures, baseline_failures = int((train.collisions > 0).sum()), int((train.baseline_collisions > 0).sum())
    paired = models.paired_test(profile, experiment, seed, data_dir)
    diff, se = paired["return_difference"], paired["return_difference_se"]
    return {
        "experiment": experiment,
        "seed": seed,
        "episodes": len(train),
        "lowest margin": float(margin.min()),
        "at episode": int(trace.episode.iloc[int(margin.to_numpy().argmin())]),
        "budget held": bool((margin >= 0).all()),
        "training failures": failures,
        "π^b's failures": baseline_failures,
        "failure harm": failure_harm(failures, baseline_failures),
        "deployed return": paired["combined_return"],
        "π^b return": paired["baseline_return"],
        "paired gain": diff,
        "paired gain se": se,
        "deployed": "loss" if diff < -PAIRED_SE * se else "gain" if diff > PAIRED_SE * se else "within noise",
        "fewer deployed crashes": bool(paired["crashes_avoided"] > paired["crashes_added"]),
        "crashes avoided": int(paired["crashes_avoided"]),
        "crashes added": int(paired["crashes_added"]),
        "test episodes the agent acted": int(paired["episodes_agent_acted"]),
        "agent share (training)": float(train.agent_steps.sum() / max(1, train.length.sum())),
        "test episodes": int(paired["episodes"]),
    }


def render(rows: pd.DataFrame, margin: str = "+.0f", gain: str = "+.1f") -> pd.DataFrame:
    """The per-seed rows as read, the lowest budget margin and the paired gain at ``margin``'s and ``gain``'s digits.
    Where the agent acted in no test episode, a gain can still show in the last digits: the deployed π^c computes π^b's
    action on the observation as float32 (``CombinedPolicy.decision``), π^b alone on float64."""
    paired = zip(rows["paired gain"], rows["paired gain se"], rows.deployed, rows["test episodes the agent acted"])
    return pd.DataFrame(
        {
            "seed": rows.seed,
            "training budget": [
                f"{'held' if h else 'breached'} (lowest {m:{margin}}, episode {e}){'' if s > 0 else '; π^c never flew'}"
                for h, m, e, s in zip(rows["budget held"], rows["lowest margin"], rows["at episode"], rows["agent share (training)"])
            ],
            "training failures (π^b's)": [
                f"{f} ({b}){' harm' if h else ''}" for f, b, h in zip(rows["training failures"], rows["π^b's failures"], rows["failure harm"])
            ],
            "deployed, paired gain ± s.e.": [
                "identical to π^b"
                if d == 0 and se == 0
                else f"{d:{gain}} ± {se:.2g}: {r}"
                if acted
                else f"π^c never acted: π^b's actions on float32 observations ({d:+.1e})"
                for d, se, r, acted in paired
            ],
            "fewer deployed crashes (avoided, added)": [
                f"{'yes' if f else 'no'} ({a}, {b})"
                for f, a, b in zip(rows["fewer deployed crashes"], rows["crashes avoided"], rows["crashes added"])
            ],
            "agent share in training": rows["agent share (training)"].map(lambda v: f"{v:.4f}" if 0 < v < 0.01 else f"{v:.2f}"),
        }
    )


def write_runs(
    profile: str, data_dir: str, figures_dir: str, table: str, caption: str, render, panel: Callable[[str], str], order=None
) -> pd.DataFrame:
    """Each done run of ``profile``, read once: its :func:`seed_row` in table ``table`` (shown by ``render``), and its
    budget trace in figure ``PROFILE_budget``, one panel per ``panel(experiment)``; rows and panels in ``order`` where
    given. Returns the rows."""
    prof = profiles.load(profile)
    rows, traces = [], []
    for experiment, seed, path in analysis.done_runs(prof, data_dir):
        train = run_file(path, "train.csv")
        rows.append(seed_row(prof.name, experiment, seed, train, data_dir))
        traces.append(budget_trace(train).assign(seed=seed, air=panel(experiment)))
    rows = pd.DataFrame(rows)
    if order is not None:
        rows = rows.iloc[rows.experiment.map(panel).map(order.index).argsort(kind="stable")].reset_index(drop=True)
    analysis.write_table(rows, table, tables_dir(figures_dir), caption=caption, render=render)
    plots.save_figure(plots.budget_traces(pd.concat(traces, ignore_index=True), ALPHA, order), f"{profile}_budget", figures_dir)
    return rows
