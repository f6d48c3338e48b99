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
from shadowrl.report.spec import Table, Value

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


def _first_at(g: pd.DataFrame, rows: pd.Series) -> str:
    return f"{int(g.timesteps[rows].iloc[0]):,}" if rows.any() else "never"


def _same_run(same: object) -> str:
    return "no cached run" if same is None or pd.isna(same) else "yes" if bool(same) else "no"


SATURATED_SHARE, LEFT_SHARE = 0.9, 0.1
"""The decision is saturated where this share of the probe states is past |pre-tanh| = :data:`SATURATED`, and has left
saturation again where under the second."""
PROBE = Table(
    "decision_probe",
    f"The decision entry while it trains (scripts/diagnose_decision.py; saturated: |pre-tanh| > {SATURATED:g}).",
    (
        Value("steps", lambda g: int(g.timesteps.iloc[-1])),
        Value("first saturated at step", lambda g: _first_at(g, g.saturated_share >= SATURATED_SHARE)),
        Value("max |pre-tanh|", lambda g: round(float(g.pre_tanh_abs_mean.max()), 1)),
        # past the first saturated evaluation (strictly), the first under the second share
        Value(
            "left saturation at step",
            lambda g: _first_at(g, (g.saturated_share >= SATURATED_SHARE).cummax().shift(fill_value=False) & (g.saturated_share < LEFT_SHARE)),
        ),
        Value("saturated at the end", lambda g: float(g.saturated_share.iloc[-1]), spec=".0%"),
        Value("pre-tanh at the end", lambda g: round(float(g.pre_tanh_mean.iloc[-1]), 1)),
        Value("agent acts (probe states)", lambda g: float(g.agent_share.iloc[-1]), spec=".0%"),
        Value("critic prefers acting", lambda g: float(g.q_act_preferred_share.iloc[-1]), spec=".0%"),
        Value("same run as the cached one", lambda g: _same_run(g.same_as_cached_run.iloc[0])),
    ),
)
"""One row per probed run and seed: when the decision first saturated, whether it left saturation again, and at the
end what the actor does and what the critic prefers (shares of the probe states, as whole percentages): the evidence
for (or against) 'frozen by saturation'."""
render_probe = PROBE.render


def probe_summary(probes: pd.DataFrame) -> pd.DataFrame:
    """:data:`PROBE`'s numbers, each run's probe rows in time order."""
    groups = probes.groupby(["run", "seed"], sort=False)
    return PROBE.numbers(({"run": run, "seed": int(seed)}, g.sort_values("timesteps").reset_index(drop=True)) for (run, seed), g in groups)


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
    PROBE.write(table, figures_dir)
    title = "Agent decision while it trains: the decision entry on 512 states of the baseline's own trajectories"
    plots.save_figure(plots.decision_probe(probes, title, SATURATED), "decision_probe", figures_dir)
    return table, ""
