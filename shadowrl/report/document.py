"""REPRODUCTION.md: the claims in short and in detail, the held-out confirmations, the calibration."""

from __future__ import annotations

import os
from typing import Optional

import pandas as pd

from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis, plots, spec, study
from shadowrl.report.common import paper_curves_or_none, tables_dir
from shadowrl.report.paths import REPO_FIGURES, template
from shadowrl.report.reproduction import (
    CLAIM_EXPERIMENTS,
    SIGNATURE_TOLERANCE,
    TREND_WINDOW,
    Claim,
    reproduction_table,
    trend_table,
)
from shadowrl.report.spec import write_study
from shadowrl.report.study import quorum, report_path
from shadowrl.report.tables import (
    agent_share_table,
    per_seed_final,
)

REPORT_TEMPLATE = template("reproduction")

CONTENTS = (
    ("heldout_q_switch", "the default Q rule on held-out seeds"),
    ("agent_decision", "the agent-decision screen and its confirmation"),
    ("peers", "shadow mode and its peers"),
    ("lunar_lander", "the lunar lander in wind and calm air"),
)
"""REPRODUCTION.md's list of study files (``peers`` is notebook 10's): each declared study goes after its ``after``."""


def contents(declared: list) -> str:
    """The study files' links, one a line, each declared study after the one it names."""
    entries = list(CONTENTS)
    for declared_study in declared:
        names = [name for name, _ in entries]
        if declared_study.after not in names:
            raise ValueError(f"Study {declared_study.name!r}: after={declared_study.after!r} names no study file; one of {names}")
        entries.insert(names.index(declared_study.after) + 1, (declared_study.document, declared_study.link))
    return ",\n".join(f"  [{link}](reproduction/{name}.md)" for name, link in entries)


def narrow_claims(summary: pd.DataFrame) -> pd.DataFrame:
    """The claims in short: the claim, the paper's number, and each reading's verdict with its seed count."""
    paper = summary["paper (final, 7.8·10⁵ steps)"].str.replace(" (7.8·10⁵)", "", regex=False)
    return pd.DataFrame(
        {
            "claim": summary.claim,
            "paper (7.8·10⁵ steps)": paper,
            "ours, literal reading": summary["verdict, the paper's reading"],
            "ours, package default": summary["verdict, the package's default"],
        }
    )


HELDOUT_TEMPLATE = template("heldout_q_switch")


def heldout_confirmation(data_dir: str, figures_dir: str, profile: Optional[str] = None) -> tuple[pd.DataFrame, str, pd.DataFrame, str]:
    """The held-out check of the default Q rule and its margin trade-off (table, verdict, trade-off, sentence).

    Writes ``tables/heldout_q_switch`` and ``margin_tradeoff`` (figure and table), and with ``profile`` (notebook 05, its
    one writer) the study file ``reproduction/heldout_q_switch.md``; without the held-out runs in ``data_dir``, empty
    tables and their one progress line as the verdict.
    """
    from shadowrl.report import confirmation

    table, verdict = confirmation.heldout_table(data_dir)
    tradeoff, sentence, text = table, "", verdict
    if not table.empty:
        tradeoff = confirmation.margin_tradeoff(data_dir)
        sentence = confirmation.tradeoff_summary(tradeoff)
        confirmation.HELDOUT.write(table, figures_dir)
        fig = plots.margin_tradeoff(tradeoff, "Held-out Q-switch models (seeds 5-9, held-out test set): decision margin raised at evaluation time")
        plots.save_figure(fig, "margin_tradeoff", figures_dir)
        columns = ["goal_rate", "agent_share", "baseline_goal_rate"]
        summary = analysis.mean_std(tradeoff.groupby("margin")[columns]).round(3)[[f"{c}_{s}" for c in columns for s in ("mean", "std")]]
        analysis.write_table(
            summary.reset_index(), "margin_tradeoff", tables_dir(figures_dir), caption="pi^c against the decision margin (evaluation only)."
        )
        text = HELDOUT_TEMPLATE.format(
            quorum=quorum(5),
            table=confirmation.render_heldout(table).to_markdown(index=False),
            verdict=verdict,
            tradeoff=sentence,
            tradeoff_table=tradeoff.groupby("margin")[["goal_rate", "agent_share"]].mean().round(3).reset_index().to_markdown(index=False),
        )
    if profile is not None:
        study.write_study_file(profile, figures_dir, "heldout_q_switch", template("study_heldout_q_switch").format(heldout=text))
    return table, verdict, tradeoff, sentence


def writes_readme(profile: str, figures_dir: str) -> bool:
    """Only the shipped profile, regenerated into the repository's own figures/, rewrites the README's numbers."""
    return profiles.load(profile).name == profiles.SHIPPED_PROFILE and os.path.abspath(figures_dir) == REPO_FIGURES


def reproduction(profile: str, data_dir: str, figures_dir: str, heatmap_seed_stats: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """The reproduction table, and the report at :func:`report_path` (the root ``REPRODUCTION.md`` for the shipped
    profile). The README's generated numbers follow once every notebook has run (``notebooks.regenerate``).

    ``heatmap_seed_stats``: :func:`heatmap_seed_stats` (one row per seed, over several scenarios).
    """
    exps = list(CLAIM_EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir)
    tr = analysis.load_train(profile, exps, data_dir)
    curves = paper_curves_or_none(data_dir)
    from shadowrl.report import own_system, variant_confirmation

    confirm_table, _, confirm_runs, _ = variant_confirmation.confirmation(data_dir)
    confirm_counts = variant_confirmation.seed_counts(confirm_runs)
    # the agent-decision form the library defaults to, by the rule of decision 0018 (docs/decisions/0018-library-defaults-rule.md)
    default_variant = own_system.chosen_variant(data_dir, confirm_counts)
    reach = defaults_reach(data_dir, default_variant)
    table = reproduction_table(ev, tr, heatmap_seed_stats, curves, reach)
    prof = profiles.load(profile)
    facts = analysis.run_facts(profile, exps, data_dir)
    analysis.write_table(table, "reproduction", tables_dir(figures_dir), caption=f"Claims of the paper's results section at {facts}.")
    test_episodes = prof.config(exps[0]).test_episodes
    per_seed, signature_table = per_seed_final(profile, data_dir, figures_dir, ev)
    share = agent_share_table(profile, data_dir, figures_dir)
    trend = trend_table(ev)  # the notebook's learning_trend() writes it as a table
    from shadowrl.report.reproduction import literal_claims, render_summary, summary_table

    analysis.write_table(
        pd.DataFrame([{"switch": "agent", "variant": default_variant}]),
        "library_defaults",
        tables_dir(figures_dir),
        caption="The agent-decision form the library defaults to, by the rule of decision 0018 (docs/decisions/0018-library-defaults-rule.md).",
    )
    from shadowrl.report.screening import claim_verdict_rows

    literal = literal_claims(data_dir, curves)
    summary = summary_table(table, confirm_table, claim_verdict_rows(confirm_runs), default_variant, reach, literal)
    analysis.write_table(
        summary,
        "reproduction_summary",
        tables_dir(figures_dir),
        caption="The paper's claims: the paper's number, ours with its literal reading and with the package's default.",
        render=render_summary,
    )
    declared = spec.declared()
    context = dict(confirm_counts=confirm_counts, curves=curves, literal=literal, prof=prof)
    declared_texts = {d.document: write_study(d, data_dir, figures_dir, **context) for d in declared}
    final = analysis.final_evals(ev)
    baseline_goal = float(final[(final.experiment == "agent_only_sparse_eps002") & (final.policy == "baseline")].goal_rate.mean())
    values = dict(
        profile=prof.name,
        facts=facts,
        table=table.to_markdown(index=False),
        test_episodes=test_episodes,
        trend=trend.to_markdown(index=False),
        per_seed=per_seed.to_markdown(index=False),
        tolerance=SIGNATURE_TOLERANCE,
        signatures=signature_table.round(3).to_markdown(index=False),
        quorum_pct=f"{study.SEED_QUORUM:.0%}",
        window_pct=f"{TREND_WINDOW:.0%}",
        rising=analysis.RISING,
        share_table=share.to_markdown(index=False),
        baseline_goal=baseline_goal,
        narrow=narrow_claims(render_summary(summary)).to_markdown(index=False),
        default_variant=default_variant,
        contents=contents(declared),
    )
    report = REPORT_TEMPLATE.format(**values)
    header = study.STUDY_HEADER.format(profile=prof.name)
    # the declared studies' files; notebooks 05, 09 and 11 write the studies they compute, fill_reproduction the peers'
    studies = {name: study.as_document(header, text) for name, text in declared_texts.items()}
    path = report_path(profile, figures_dir)
    # the whole text first, then the writes: a failure above leaves the old files in place. REPRODUCTION.md itself is
    # written once, at the end of the main job, from this body and every notebook's tables (readme.fill_reproduction)
    study.write_study_files(os.path.join(os.path.dirname(path), study.STUDY_DIR), studies)
    with open(os.path.join(tables_dir(figures_dir), study.REPORT_BODY), "w") as f:
        f.write(report)
    return table


def defaults_reach(data_dir: str, default_variant: str) -> "Optional[Claim]":
    """The two defaults compared on held-out seeds (:func:`reproduction.defaults_reach_claim`), or None before their runs."""
    from shadowrl.report.reproduction import DEFAULTS_PROFILES, defaults_reach_claim

    (q_profile, q_exp), (ad_profile, ad_exp) = DEFAULTS_PROFILES["q"], DEFAULTS_PROFILES["agent"]
    ad_exp = f"{ad_exp}{profiles.VARIANT_SEP}{default_variant}"
    try:
        frames = [analysis.load_eval(q_profile, [q_exp], data_dir), analysis.load_eval(ad_profile, [ad_exp], data_dir)]
    except (analysis.MissingResultsError, ValueError, FileNotFoundError):
        return None
    return defaults_reach_claim(
        pd.concat(frames, ignore_index=True), profiles.load(q_profile).config(q_exp), profiles.load(ad_profile).config(ad_exp)
    )


AGENT_DECISION_TEMPLATE = template("agent_decision")


def _screen_table(table: pd.DataFrame) -> str:
    """The screen's summary for the report: short stages, and the reasons below the table."""
    from shadowrl.report import screening

    if not len(table):
        return ""
    compact, reasons = screening.compact_stages(screening.render_summary(table)[screening.SUMMARY_COLUMNS])
    return compact.to_markdown(index=False) + ("\n\nWhy each stage:\n\n" + reasons if reasons else "")


def write_agent_decision(profile: str, data_dir: str, figures_dir: str) -> None:
    """``reproduction/agent_decision.md``: the screen and its confirmation, the η trade-off and the two machines, written
    by notebook 09, which computes them (writes ``tables/eta_tradeoff``, ``previous_machines`` and the η figure)."""
    text = agent_decision_section(data_dir) + "\n" + eta_section(data_dir, figures_dir) + "\n" + machines_section(data_dir, figures_dir)
    study.write_study_file(profile, figures_dir, "agent_decision", template("study_agent_decision").format(agent_decision=text))


def eta_section(data_dir: str, figures_dir: str) -> str:
    """How far agent decision goes towards "over 90 % baseline steps": the η trade-off of saved models (issue 25)."""
    from shadowrl.report import eta_tradeoff

    table = eta_tradeoff.tradeoff(data_dir)
    text = (
        '**How far agent decision goes towards "over 90 % baseline steps"** (issue 25; evaluation of saved models at '
        f"raised η, no retraining, `shadowrl/report/eta_tradeoff.py`): {eta_tradeoff.summary(table, data_dir)}"
    )
    if table.empty:
        return text
    mean = table.groupby(["experiment", "eta"])[["goal_rate", "agent_share", "baseline_goal_rate"]].mean().round(3).reset_index()
    seeds = "; ".join(f"{e}: seeds {', '.join(str(v) for v in sorted(g.seed.unique()))}" for e, g in table.groupby("experiment", sort=False))
    analysis.write_table(
        mean, "eta_tradeoff", tables_dir(figures_dir), caption=f"π^c against the deployment threshold η (mean over the saved models: {seeds})."
    )
    eta_tradeoff.figure(table, figures_dir)
    return text + "\n\n" + mean.to_markdown(index=False) + "\n\nPer seed: `figures/eta_tradeoff.png`."


def machines_section(data_dir: str, figures_dir: str) -> str:
    """The same runs on two machines: shipped runs retrained in a later session against the copies kept from before."""
    from shadowrl.report import machines

    table = machines.compare(data_dir)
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
        f"{machines.summary(table)}\n\n{table.to_markdown(index=False)}\n"
    )


def agent_decision_section(data_dir: str) -> str:
    """The REPRODUCTION.md section on the agent-decision screen and confirmation, generated from the study runs."""
    from shadowrl.report import screening, variant_confirmation

    prof = profiles.load(screening.SCREEN_PROFILE)
    try:
        table, note, _ = screening.study_summary(prof, data_dir)
    except analysis.MissingResultsError as exc:
        return f"The screen needs the `{profiles.SHIPPED_PROFILE}` runs as its control: {exc}"
    shipped = [n for n, c in registry.EXPERIMENTS.items() if c.switch == "agent"]
    shipped_runs = screening.per_run(analysis.load_eval(profiles.SHIPPED_PROFILE, shipped, data_dir).assign(variant="shipped"))
    confirm_table, verdicts, _, confirm_note = variant_confirmation.confirmation(data_dir, screen=table)
    confirm_tables = (
        ""
        if confirm_table.empty
        else variant_confirmation.render_confirmation(confirm_table).to_markdown(index=False) + "\n\n" + verdicts.to_markdown(index=False)
    )
    return (
        AGENT_DECISION_TEMPLATE.format(
            frozen=int(shipped_runs.frozen.sum()),
            runs=len(shipped_runs),
            at_baseline=int((shipped_runs.frozen_at == "π^b").sum()),
            taken_over=int((shipped_runs.frozen_at == "agent").sum()),
            study=prof.name,
            screen_steps=max(prof.config(n).total_steps for n in prof.names()),
            shipped=profiles.SHIPPED_PROFILE,
            screen_note=note[0].upper() + note[1:],
            screen_table=_screen_table(table),
            confirm=variant_confirmation.CONFIRM_PROFILE,
            confirm_note=confirm_note,
            confirm_tables=confirm_tables,
        ).rstrip()
        + "\n"
    )
