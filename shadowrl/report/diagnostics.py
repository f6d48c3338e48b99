"""Diagnostics of the agent switch's decision entry while it trains (issue 12: why does it freeze?): the report
reads what :class:`shadowrl.probes.DecisionProbe` wrote (``scripts/diagnose_decision.py`` trains with it).

Every ``every`` steps the probe records, on a fixed batch of observations, the decision's *pre-tanh* value (past
|pre| = 3 tanh passes 1 % of the critic's gradient), the share of states where the agent would act, the critic's
slope along the decision entry and its step between acting and deferring, ``Q(s, [a^a, +1]) - Q(s, [a^a, -1])``.
It only reads (no gradient steps, no random numbers), so a probed run is the same run as an unprobed one with the
same seed; the script checks that against the shipped runs' ``eval.csv``.
"""

from __future__ import annotations

import glob
import json
import os

import pandas as pd

from shadowrl.probes import PROBE_COLUMNS, SATURATED, DecisionProbe  # noqa: F401  (the probe the report reads)
from shadowrl.report import plots
from shadowrl.report.analysis import write_table
from shadowrl.report.common import tables_dir

PROBE_DIR = os.path.join("diagnostics", "decision_probe")
"""Where scripts/diagnose_decision.py writes, below the data directory: PROFILE/NAME/seed_N/probe.csv."""


def load_probes(data_dir: str) -> pd.DataFrame:
    """Every probe run (its meta.json written last), as one DataFrame with ``run``, ``seed`` and ``same_as_cached_run`` columns."""
    frames = []
    for meta_path in sorted(glob.glob(os.path.join(data_dir, PROBE_DIR, "*", "*", "seed_*", "meta.json"))):
        with open(meta_path) as f:
            meta = json.load(f)
        frames.append(
            pd.read_csv(os.path.join(os.path.dirname(meta_path), "probe.csv")).assign(
                run=f"{meta['profile']}/{meta['experiment']}", seed=meta["seed"], same_as_cached_run=meta["same_as_cached_run"]
            )
        )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def probe_summary(probes: pd.DataFrame) -> pd.DataFrame:
    """One row per probed run and seed: when the decision first saturated (>= 90 % of the states past
    |pre-tanh| = 3), whether it left saturation again (< 10 %), and at the end what the actor does and
    what the critic prefers: the evidence for (or against) 'frozen by saturation'."""
    rows = []
    for (run, seed), g in probes.groupby(["run", "seed"], sort=False):
        g = g.sort_values("timesteps").reset_index(drop=True)
        sat = g.index[g.saturated_share >= 0.9]
        left = g.index[(g.index > sat[0]) & (g.saturated_share < 0.1)] if len(sat) else []
        last, same = g.iloc[-1], g.same_as_cached_run.iloc[0]
        rows.append(
            {
                "run": run,
                "seed": int(seed),
                "steps": int(last.timesteps),
                "first saturated at step": f"{int(g.timesteps[sat[0]]):,}" if len(sat) else "never",
                "max |pre-tanh|": round(float(g.pre_tanh_abs_mean.max()), 1),
                "left saturation at step": f"{int(g.timesteps[left[0]]):,}" if len(left) else "never",
                "saturated at the end": float(last.saturated_share),
                "pre-tanh at the end": round(float(last.pre_tanh_mean), 1),
                "agent acts (probe states)": float(last.agent_share),
                "critic prefers acting": float(last.q_act_preferred_share),
                "same run as the cached one": "no cached run" if same is None or pd.isna(same) else "yes" if bool(same) else "no",
            }
        )
    return pd.DataFrame(rows)


PROBE_SHARES = ("saturated at the end", "agent acts (probe states)", "critic prefers acting")
"""The probe table's shares of the probe states (numbers in the CSV, percentages as read)."""


def render_probe(table: pd.DataFrame) -> pd.DataFrame:
    """The probe table as read: its shares as whole percentages."""
    return table.assign(**{column: [f"{v:.0%}" for v in table[column]] for column in PROBE_SHARES})


def probe_report(data_dir: str, figures_dir: str) -> tuple[pd.DataFrame, str]:
    """The probe's table (numbers: :func:`render_probe` shows it) and figure (``decision_probe``); the note is empty
    (the shipped probes are in, and no more are made)."""
    probes = load_probes(data_dir)
    if probes.empty:  # a data folder without the probes (a smoke regeneration)
        return (
            pd.DataFrame(),
            f"no probe runs in {data_dir}: `python scripts/diagnose_decision.py --profile reduced --experiments agent_decision_dense_eps02 --seeds 0 1 --steps 10000`",
        )
    table = probe_summary(probes)
    write_table(
        table,
        "decision_probe",
        tables_dir(figures_dir),
        caption=f"The decision entry while it trains (scripts/diagnose_decision.py; saturated: |pre-tanh| > {SATURATED:g}).",
        render=render_probe,
    )
    title = "Agent decision while it trains: the decision entry on 512 states of the baseline's own trajectories"
    plots.save_figure(plots.decision_probe(probes, title, SATURATED), "decision_probe", figures_dir)
    return table, ""
