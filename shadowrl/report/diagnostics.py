"""Diagnostics of the agent switch's decision entry while it trains (issue 12: why does it freeze?): the report
reads what :class:`shadowrl.probes.DecisionProbe` wrote.

:class:`DecisionProbe` watches an off-policy actor-critic (DDPG, TD3) trained on an agent-switch env,
whose last action entry is the raw decision in [-1, 1]. Every ``every`` steps it records, on a fixed
batch of observations:

- the decision's *pre-tanh* value (saturation: tanh's gradient is ``1 - tanh^2``, so at |pre| = 3 it
  passes 1 % of the critic's gradient) and the share of states where the agent would act;
- the critic's slope along the decision entry at the actor's action, ``dQ/d(raw decision)``: what the
  deterministic policy gradient feeds the decision entry;
- the critic's step between acting and deferring, ``Q(s, [a^a, +1]) - Q(s, [a^a, -1])``, with the
  actor's own ``a^a``: which side the critic prefers.

The callback only reads (no gradient steps, no random numbers), so a probed run is the same run as
an unprobed one with the same seed; ``scripts/diagnose_decision.py`` checks that against the shipped
runs' ``eval.csv``.
"""

from __future__ import annotations

import os

from shadowrl.probes import PROBE_COLUMNS, SATURATED, DecisionProbe  # noqa: F401  (the probe the report reads)

PROBE_DIR = os.path.join("diagnostics", "decision_probe")
"""Where scripts/diagnose_decision.py writes, below the data directory: PROFILE/NAME/seed_N/probe.csv."""


def load_probes(data_dir: str):
    """Every finished probe run (its meta.json written last), as one DataFrame with ``run``, ``seed`` and
    ``same_as_cached_run`` columns; empty if there is none."""
    import glob
    import json

    import pandas as pd

    frames = []
    for meta_path in sorted(glob.glob(os.path.join(data_dir, PROBE_DIR, "*", "*", "seed_*", "meta.json"))):
        run_dir = os.path.dirname(meta_path)
        if run_dir.endswith(".tmp"):  # a probe still being written (scripts/diagnose_decision.py moves it into place)
            continue
        with open(meta_path) as f:
            meta = json.load(f)
        frames.append(
            pd.read_csv(os.path.join(run_dir, "probe.csv")).assign(
                run=f"{meta['profile']}/{meta['experiment']}", seed=meta["seed"], same_as_cached_run=meta["same_as_cached_run"]
            )
        )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _same(value) -> str:
    import pandas as pd

    return "no cached run" if value is None or pd.isna(value) else "yes" if bool(value) else "no"


def probe_summary(probes):
    """One row per probed run and seed: when the decision first saturated (>= 90 % of the states past
    |pre-tanh| = 3), whether it left saturation again (< 10 %), and at the end what the actor does and
    what the critic prefers: the evidence for (or against) 'frozen by saturation'."""
    import pandas as pd

    rows = []
    for (run, seed), g in probes.groupby(["run", "seed"], sort=False):
        g = g.sort_values("timesteps").reset_index(drop=True)
        sat = g.index[g.saturated_share >= 0.9]
        left = g.index[(g.index > sat[0]) & (g.saturated_share < 0.1)] if len(sat) else []
        last = g.iloc[-1]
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
                "same run as the cached one": _same(g.same_as_cached_run.iloc[0]),
            }
        )
    return pd.DataFrame(rows)


PROBE_SHARES = ("saturated at the end", "agent acts (probe states)", "critic prefers acting")
"""The probe table's shares of the probe states (numbers in the CSV, percentages as read)."""


def render_probe(table):
    """The probe table as read: its shares as whole percentages."""
    shown = table.copy()
    for column in PROBE_SHARES:
        shown[column] = [f"{v:.0%}" for v in table[column]]
    return shown


def probe_report(data_dir: str, figures_dir: str):
    """The probe's table (numbers: :func:`render_probe` shows it) and figure (``decision_probe``), or ``(empty, note)``
    when no probe has run."""
    import pandas as pd

    from shadowrl.report import plots
    from shadowrl.report.analysis import write_table

    probes = load_probes(data_dir)
    if probes.empty:
        return pd.DataFrame(), (
            "no probe runs yet: `python scripts/diagnose_decision.py --profile reduced --experiments "
            "agent_decision_dense_eps02 --seeds 0 1 --steps 10000`"
        )
    table = probe_summary(probes)
    write_table(
        table,
        "decision_probe",
        os.path.join(figures_dir, "tables"),
        caption=f"The decision entry while it trains (scripts/diagnose_decision.py; saturated: |pre-tanh| > {SATURATED:g}).",
        render=render_probe,
    )
    fig = plots.decision_probe(probes, f"Agent decision while it trains: the decision entry on {PROBE_STATES_NOTE}", SATURATED)
    plots.save_figure(fig, "decision_probe", figures_dir)
    return table, ""


PROBE_STATES_NOTE = "512 states of the baseline's own trajectories"
