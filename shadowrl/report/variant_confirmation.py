"""Confirming the screen's choice on held-out seeds (issue 12): the ``ad_confirm`` profile, its criterion, its tables.

The screen (:mod:`shadowrl.report.screening`) ranked the readings of agent decision on seeds 0-2; this module judges
the variant(s) it chose (profile ``ad_confirm``) on seeds 5-9 and a held-out test set, by the criterion in
decision 0012 (docs/decisions/0012-confirming-the-chosen-variant.md).
"""

from __future__ import annotations

import dataclasses
from typing import Optional

import pandas as pd

from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis, eta_tradeoff, machines, screening
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import template
from shadowrl.report.reproduction import NOT_IN_SCOPE
from shadowrl.report.spec import Count, PerSeed, Spread, Table, Value
from shadowrl.report.study import eval_rows, quorum, runs_done, waiting, write_study_file

CONFIRM_PROFILE = "ad_confirm"
"""The chosen variant(s) on seeds 5-9, the held-out test set, every agent-decision experiment (docs/decisions.md)."""
CONFIRM_QUORUM = quorum(5)
"""Confirmed with pi^c above pi^b in at least 4 of 5 seeds in both ranked experiments."""
ABOVE = "seeds above π^b"


def confirmation_role(variant: str, table: pd.DataFrame) -> str:
    """What a variant of the confirmation profile stands for, against the finished screen's summary ``table`` (decision
    0012 (docs/decisions/0012-confirming-the-chosen-variant.md), "The leader's confirmation may start early")."""
    chosen = screening.choose(table)
    if variant not in chosen:
        return "confirmed early as the leader; not the screen's final choice"
    return "the screen's choice" if len(chosen) == 1 else f"one of the screen's {len(chosen)} choices, tied on k"


CONFIRMATION = Table(
    "confirmation_PROFILE",  # written under its profile's name, with a caption naming the variants (confirmation_report)
    "",
    (
        Spread("π^c goal rate", "goal_rate"),
        PerSeed("goal_rate"),
        Value("π^b goal rate", lambda g: g.baseline_goal_rate.mean(), 2),
        Count(ABOVE, lambda g: (g.delta > 0).sum()),  # as seed_counts counts them
        Count("frozen seeds", lambda g: g.frozen.sum()),
        Spread("agent share", "agent_share"),
    ),
)
"""Per variant and experiment (and its seeds): π^c's goal rate (mean, std and per seed), π^b's, seeds above it, frozen
seeds, the share."""
render_confirmation = CONFIRMATION.render


def confirmation(
    data_dir: str, profile: str = CONFIRM_PROFILE, screen: Optional[pd.DataFrame] = None
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str]:
    """The confirmation of the screen's choice: ``(per_experiment, verdicts, eval_rows, note)``.

    ``per_experiment``: :data:`CONFIRMATION`'s numbers; ``verdicts``: the three agent-decision claims per variant, judged
    per seed; ``note``: the criterion's verdict per variant, whose role is read from the screen's summary ``screen``
    (:func:`screening.study_summary`, loaded where the caller does not hold it). Without the runs in ``data_dir``:
    empty tables, and its one progress line."""
    if wait := waiting(data_dir, profile):
        return pd.DataFrame(), pd.DataFrame(), pd.DataFrame(), wait
    prof = profiles.load(profile)
    df = eval_rows(prof, data_dir)
    if screen is None:
        screen, _, _ = screening.study_summary(profiles.load(screening.SCREEN_PROFILE), data_dir)
    groups = screening.per_run(df).groupby(["variant", "experiment"], sort=False)
    table = CONFIRMATION.numbers(({"variant": v, "experiment": e, "seeds": len(g)}, g) for (v, e), g in groups)
    counts = table.set_index(["variant", "experiment"])
    lines = [runs_done(prof, data_dir, of=f" of `{prof.name}`") + "."]
    for variant in prof.variants:
        ranked = {e: counts.loc[(variant, e)] for e in screening.RANKED}  # every variant confirms the two ranked experiments
        ok = all(c[ABOVE] >= CONFIRM_QUORUM for c in ranked.values())
        lines.append(
            f"`{variant}` ({confirmation_role(variant, screen)}): **{'confirmed' if ok else 'not confirmed'}**: π^c above π^b in "
            + " and ".join(f"{c[ABOVE]} of {c.seeds} seeds ({e})" for e, c in ranked.items())
            + f" (criterion: at least {CONFIRM_QUORUM} of 5 in both)."
        )
    # past ``waiting`` every planned run is in (the profile is not closed): a claim outside a variant's runs is out of its scope
    return table, screening.claim_verdicts(df, NOT_IN_SCOPE), df, " ".join(lines)


def seed_counts(study_df: pd.DataFrame) -> pd.DataFrame:
    """Per (variant, experiment) of the confirmation's runs (:func:`confirmation`'s third value): ``seeds`` done and
    ``above``, the seeds whose π^c ends above π^b, for rules that read them; none where the confirmation is not in the
    data folder (a smoke regeneration)."""
    if study_df.empty:
        return pd.DataFrame(columns=["variant", "experiment", "seeds", "above"])
    runs = screening.per_run(study_df).assign(above=lambda r: r.delta > 0)
    return runs.groupby(["variant", "experiment"], sort=False).agg(seeds=("seed", "size"), above=("above", "sum")).reset_index()


def confirmed_variants(data_dir: str, profile: str = CONFIRM_PROFILE) -> list[str]:
    """The variants of the confirmation profile whose figures (Fig. 3, the λ sweep) can be drawn in full once its runs
    are in: those that run every experiment (a variant narrowed by ``variant_experiments`` does not)."""
    prof = profiles.load(profile)
    return [] if waiting(data_dir, profile) else [v for v in prof.variants if v not in prof.variant_experiments]


def variant_eval(data_dir: str, variant: str, profile: str = CONFIRM_PROFILE) -> tuple[pd.DataFrame, str]:
    """A confirmed variant's eval rows under the registry's experiment names (so the paper-set figures draw
    them), and the facts for a title."""
    prof = profiles.load(profile)
    df = eval_rows(prof, data_dir)
    cfg = prof.config(f"{prof.experiments[0]}{profiles.VARIANT_SEP}{variant}")
    facts = f"profile {prof.name}, variant {variant}: seeds {min(cfg.seeds)}-{max(cfg.seeds)}, held-out test set, {cfg.total_steps:,} steps"
    return df[df.variant == variant].drop(columns="variant"), facts


def confirmation_report(
    data_dir: str, figures_dir: str, profile: str = CONFIRM_PROFILE, screen: Optional[pd.DataFrame] = None
) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """:func:`confirmation` (``screen`` as there), written as tables and a per-seed curve figure once there are runs."""
    from shadowrl.report import plots

    table, verdicts, df, note = confirmation(data_dir, profile, screen)
    if table.empty:
        return table, verdicts, note
    prof = profiles.load(profile)
    caption = f"Agent decision on held-out seeds (the screen's choice, or its leader confirmed early): {note}"
    dataclasses.replace(CONFIRMATION, name=f"confirmation_{prof.name}", caption=caption).write(table, figures_dir)
    caption = "Agent-decision claims of the confirmed variant(s), judged per seed."
    analysis.write_table(verdicts, f"confirmation_{prof.name}_claims", tables_dir(figures_dir), caption=caption)
    budget = max(prof.config(n).total_steps for n in prof.names())
    title = f"Confirmation {prof.name} ({budget:,} steps, held-out seeds and test set): π^c per seed"
    fig = plots.variant_curves(df, [e for e in prof.experiments if (df.experiment == e).any()], title)
    plots.save_figure(fig, f"confirmation_{prof.name}", figures_dir)
    return table, verdicts, note


def section(data_dir: str) -> str:
    """The agent-decision study's screen and confirmation, generated from their runs (the shipped agent-decision runs'
    frozen counts first, which the screen set out to mend)."""
    prof = profiles.load(screening.SCREEN_PROFILE)
    try:
        table, note, _ = screening.study_summary(prof, data_dir)
    except analysis.MissingResultsError as exc:
        return f"The screen needs the `{profiles.SHIPPED_PROFILE}` runs as its control: {exc}"
    shipped = [n for n, c in registry.EXPERIMENTS.items() if c.switch == "agent"]
    shipped_runs = screening.per_run(analysis.load_eval(profiles.SHIPPED_PROFILE, shipped, data_dir).assign(variant="shipped"))
    # the report's summary: short stages, and the reasons below the table
    compact, reasons = screening.compact_stages(screening.render_summary(table)[screening.SUMMARY_COLUMNS])
    confirm_table, verdicts, _, confirm_note = confirmation(data_dir, screen=table)
    confirm_tables = [] if confirm_table.empty else [render_confirmation(confirm_table), verdicts]
    text = template("agent_decision").format(
        frozen=int(shipped_runs.frozen.sum()),
        runs=len(shipped_runs),
        at_baseline=int((shipped_runs.frozen_at == "π^b").sum()),
        taken_over=int((shipped_runs.frozen_at == "agent").sum()),
        study=prof.name,
        screen_steps=max(prof.config(n).total_steps for n in prof.names()),
        shipped=profiles.SHIPPED_PROFILE,
        screen_note=note[0].upper() + note[1:],
        screen_table=compact.to_markdown(index=False) + ("\n\nWhy each stage:\n\n" + reasons if reasons else ""),
        confirm=CONFIRM_PROFILE,
        confirm_note=confirm_note,
        confirm_tables="\n\n".join(shown.to_markdown(index=False) for shown in confirm_tables),
    )
    return text.rstrip() + "\n"


def write_agent_decision(profile: str, data_dir: str, figures_dir: str) -> None:
    """``reproduction/agent_decision.md``: the screen and its confirmation, the η trade-off and the two machines, written
    by notebook 09, which computes them (writes ``tables/eta_tradeoff``, ``previous_machines`` and the η figure)."""
    text = section(data_dir) + "\n" + eta_tradeoff.section(data_dir, figures_dir) + "\n" + machines.section(data_dir, figures_dir)
    write_study_file(profile, figures_dir, "agent_decision", template("study_agent_decision").format(agent_decision=text))
