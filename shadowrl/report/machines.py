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
from shadowrl.report.paths import sentences

PREVIOUS_DIR = "previous_machines"
NUMBERS = ["return_mean", "return_std", "goal_rate", "collision_rate", "agent_share"]


def previous_runs(data_dir: str) -> list[RunKey]:
    """The runs with a copy kept from another machine."""
    root, keys = os.path.join(data_dir, PREVIOUS_DIR), []
    for path in sorted(glob.glob(os.path.join(root, "*", "*", "seed_*", "eval.csv"))):
        profile, experiment, seed = os.path.relpath(os.path.dirname(path), root).split(os.sep)
        keys.append(RunKey(profile, experiment, int(seed.removeprefix("seed_"))))
    return keys


def first_difference(before: pd.DataFrame, now: pd.DataFrame, keys: list[str], columns: list[str]) -> pd.Series | None:
    """The first row (in ``keys`` order) of ``before`` whose ``columns`` differ at all in ``now``; None if none do."""
    merged = before.merge(now, on=keys, suffixes=("_before", "_now"))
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
        goal = {label: ev[ev.timesteps == ev.timesteps.max()].set_index("policy").goal_rate for label, ev in (("before", old_ev), ("now", new_ev))}
        rows.append(
            {
                "run": str(key),
                "previous commit": str(old_meta.get("git_commit", ""))[:7],
                "eval.csv identical": ev_diff is None,
                "first differing evaluation": "" if ev_diff is None else f"step {int(ev_diff.timesteps)}, {ev_diff.policy}",
                "first differing training episode": "" if tr_diff is None else int(tr_diff.episode),
                "π^c goal rate before": float(goal["before"]["combined"]),
                "π^c goal rate now": float(goal["now"]["combined"]),
                "π^b goal rate": float(goal["now"]["baseline"]),
                "above π^b before": bool(goal["before"]["combined"] > goal["before"]["baseline"]),
                "above π^b now": bool(goal["now"]["combined"] > goal["now"]["baseline"]),
            }
        )
    return pd.DataFrame(rows)


def summary(table: pd.DataFrame) -> str:
    """What the retrained runs show, in the sentences of ``templates/machines.md`` that apply."""
    identical = int(table["eval.csv identical"].sum())
    flipped = table[table["above π^b before"] != table["above π^b now"]]
    said = ["retrained", *(["differ"] if identical < len(table) else []), "flipped" if len(flipped) else "none flipped"]
    at_zero = int(table["first differing evaluation"].str.startswith("step 0,").sum())
    fields = {"runs": len(table), "identical": identical, "differ": len(table) - identical, "at_zero": at_zero, "flipped": len(flipped)}
    return " ".join(sentences("machines")[name] for name in said).format(**fields, which=", ".join(flipped.run))


def section(data_dir: str, figures_dir: str) -> str:
    """The agent-decision study's paragraph on the determinism check of issue 25, with ``tables/previous_machines``
    written; empty without retrained runs in ``data_dir``."""
    table = compare(data_dir)
    if table.empty:
        return ""
    caption = "Shipped runs retrained on a fresh machine, against the runs they replaced (data/previous_machines/)."
    analysis.write_table(table, "previous_machines", tables_dir(figures_dir), caption=caption)
    return f"\n{sentences('machines')['section'].format(summary=summary(table))}\n\n{table.to_markdown(index=False)}\n"
