"""The same run on two machines: shipped runs retrained elsewhere, against the copies kept from before (issue 25).

A run is deterministic on one machine: the same code and seed give the same numbers, to the last digit (the
tests check it). On another machine torch may pick other vector kernels, which round the networks' arithmetic
differently; the difference starts in the last digits of the first evaluation and training drifts from there.
When a shipped run is retrained on another machine (a config change that makes it stale, such as turning on
``save_model``), the run it replaces is kept under ``data/previous_machines/PROFILE/EXPERIMENT/seed_N/``
(``eval.csv``, ``train.csv``, ``meta.json``, as committed) and compared here with the run that ships.
"""

from __future__ import annotations

import glob
import json
import os

import pandas as pd

from shadowrl.experiments.cache import DONE, RunKey, run_dir
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir

PREVIOUS_DIR = "previous_machines"
NUMBERS = ["return_mean", "return_std", "goal_rate", "collision_rate", "agent_share"]


def previous_runs(data_dir: str) -> list[RunKey]:
    """The runs with a copy kept from another machine."""
    paths = sorted(glob.glob(os.path.join(data_dir, PREVIOUS_DIR, "*", "*", "seed_*", "eval.csv")))
    keys = []
    for path in paths:
        folder = os.path.dirname(path)
        experiment_dir = os.path.dirname(folder)
        keys.append(
            RunKey(
                os.path.basename(os.path.dirname(experiment_dir)), os.path.basename(experiment_dir), int(os.path.basename(folder).split("_", 1)[1])
            )
        )
    return keys


def first_difference(before: pd.DataFrame, now: pd.DataFrame, keys: list[str], columns: list[str]) -> pd.Series | None:
    """The first row (in ``keys`` order) of ``before`` whose ``columns`` differ at all in ``now``; None if none do."""
    merged = before.merge(now, on=keys, suffixes=("_before", "_now"))
    if merged.empty:
        return None
    differs = pd.concat([merged[f"{c}_before"] != merged[f"{c}_now"] for c in columns], axis=1).any(axis=1)
    return merged[differs].iloc[0] if differs.any() else None


def compare(data_dir: str) -> pd.DataFrame:
    """One row per run with a previous copy: where the two first differ, and the final numbers on each machine."""
    rows = []
    for key in previous_runs(data_dir):
        old_dir, new_dir = run_dir(os.path.join(data_dir, PREVIOUS_DIR), key), run_dir(data_dir, key)
        if not os.path.exists(os.path.join(new_dir, DONE)):
            continue
        old_ev, new_ev = (pd.read_csv(os.path.join(d, "eval.csv")) for d in (old_dir, new_dir))
        old_tr, new_tr = (pd.read_csv(os.path.join(d, "train.csv")) for d in (old_dir, new_dir))
        with open(os.path.join(old_dir, "meta.json")) as f:
            old_meta = json.load(f)
        ev_diff = first_difference(old_ev, new_ev, ["timesteps", "policy"], NUMBERS)
        tr_diff = first_difference(old_tr, new_tr, ["episode"], ["timesteps", "return", "agent_steps"])
        final = {label: ev[ev.timesteps == ev.timesteps.max()].set_index("policy") for label, ev in (("before", old_ev), ("now", new_ev))}
        rows.append(
            {
                "run": str(key),
                "previous commit": str(old_meta.get("git_commit", ""))[:7],
                "eval.csv identical": ev_diff is None,
                "first differing evaluation": "" if ev_diff is None else f"step {int(ev_diff.timesteps)}, {ev_diff.policy}",
                "first differing training episode": "" if tr_diff is None else int(tr_diff.episode),
                "π^c goal rate before": float(final["before"].loc["combined", "goal_rate"]),
                "π^c goal rate now": float(final["now"].loc["combined", "goal_rate"]),
                "π^b goal rate": float(final["now"].loc["baseline", "goal_rate"]),
                "above π^b before": bool(final["before"].loc["combined", "goal_rate"] > final["before"].loc["baseline", "goal_rate"]),
                "above π^b now": bool(final["now"].loc["combined", "goal_rate"] > final["now"].loc["baseline", "goal_rate"]),
            }
        )
    return pd.DataFrame(rows)


def summary(table: pd.DataFrame) -> str:
    """One sentence on what the retrained runs show; empty without any."""
    if table.empty:
        return ""
    identical = int(table["eval.csv identical"].sum())
    flipped = table[table["above π^b before"] != table["above π^b now"]]
    text = (
        f"{len(table)} shipped runs were retrained in a later session, on a fresh machine, because their config changed; "
        f"{identical} of {len(table)} came out with an identical `eval.csv`."
    )
    if identical < len(table):
        at_zero = int(table["first differing evaluation"].str.startswith("step 0,").sum())
        text += (
            f" In {at_zero} of the {len(table) - identical} that differ, the difference is there at step 0, before any gradient step. "
            "`python scripts/rerun_probe.py` trains the first steps with the old code and with today's on one machine, which tells "
            "the code's part from the machine's (its results: decision 0012 (docs/decisions/0012-confirming-the-chosen-variant.md), 2026-12-18)."
        )
    if len(flipped):
        text += f" Above or below π^b changed in {len(flipped)} of {len(table)}: " + ", ".join(flipped.run) + "."
    else:
        text += " None changed side of π^b."
    return text


def section(data_dir: str, figures_dir: str) -> str:
    """The agent-decision study's paragraph on the determinism check of issue 25, with ``tables/previous_machines``
    written; empty without retrained runs in ``data_dir``."""
    table = compare(data_dir)
    if table.empty:
        return ""
    analysis.write_table(
        table,
        "previous_machines",
        tables_dir(figures_dir),
        caption="Shipped runs retrained on a fresh machine, against the runs they replaced (data/previous_machines/).",
    )
    return (
        "\n**The same run on two machines** (the determinism check of issue 25; `shadowrl/report/machines.py`): "
        f"{summary(table)}\n\n{table.to_markdown(index=False)}\n"
    )
