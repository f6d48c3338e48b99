"""REPRODUCTION.md: the claims in short and in detail, and the declared studies' files (``spec.declared``).

Notebooks 05 and 09 write the study files they compute through the two writers it names, whose studies' modules hold
them: :func:`~shadowrl.report.confirmation.heldout_confirmation` and
:func:`~shadowrl.report.variant_confirmation.write_agent_decision`."""

from __future__ import annotations

import os
from typing import Optional

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, own_system, spec, study, variant_confirmation
from shadowrl.report.common import paper_curves_or_none, tables_dir
from shadowrl.report.confirmation import heldout_confirmation as heldout_confirmation
from shadowrl.report.paths import REPO_FIGURES, template
from shadowrl.report.reproduction import (
    CLAIM_EXPERIMENTS,
    DEFAULTS_PROFILES,
    SIGNATURE_TOLERANCE,
    TREND_WINDOW,
    Claim,
    defaults_reach_claim,
    literal_claims,
    render_summary,
    reproduction_table,
    summary_table,
    trend_table,
)
from shadowrl.report.screening import claim_verdict_rows
from shadowrl.report.spec import write_study
from shadowrl.report.study import report_path
from shadowrl.report.tables import agent_share_table, per_seed_final
from shadowrl.report.variant_confirmation import write_agent_decision as write_agent_decision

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


def writes_readme(profile: str, figures_dir: str) -> bool:
    """Only the shipped profile, regenerated into the repository's own figures/, rewrites the README's numbers."""
    return profiles.load(profile).name == profiles.SHIPPED_PROFILE and os.path.abspath(figures_dir) == REPO_FIGURES


def reproduction(profile: str, data_dir: str, figures_dir: str, heatmap_seed_stats: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """The reproduction table; its report's body and the declared studies' files beside the report (:func:`report_path`).
    REPRODUCTION.md itself and the README's numbers follow once every notebook has run (``notebooks.regenerate``).

    ``heatmap_seed_stats``: :func:`heatmap_seed_stats` (one row per seed, over several scenarios).
    """
    exps, prof, tables = list(CLAIM_EXPERIMENTS), profiles.load(profile), tables_dir(figures_dir)
    ev, tr = analysis.load_eval(profile, exps, data_dir), analysis.load_train(profile, exps, data_dir)
    curves = paper_curves_or_none(data_dir)
    confirm_table, _, confirm_runs, _ = variant_confirmation.confirmation(data_dir)
    confirm_counts = variant_confirmation.seed_counts(confirm_runs)
    # the agent-decision form the library defaults to, by the rule of decision 0018 (docs/decisions/0018-library-defaults-rule.md)
    default_variant = own_system.chosen_variant(data_dir, confirm_counts)
    reach = defaults_reach(data_dir, default_variant)
    table = reproduction_table(ev, tr, heatmap_seed_stats, curves, reach)
    facts = analysis.run_facts(profile, exps, data_dir)
    analysis.write_table(table, "reproduction", tables, caption=f"Claims of the paper's results section at {facts}.")
    per_seed, signature_table = per_seed_final(profile, data_dir, figures_dir, ev)
    share = agent_share_table(profile, data_dir, figures_dir)
    rule = "The agent-decision form the library defaults to, by the rule of decision 0018 (docs/decisions/0018-library-defaults-rule.md)."
    analysis.write_table(pd.DataFrame([{"switch": "agent", "variant": default_variant}]), "library_defaults", tables, caption=rule)
    literal = literal_claims(data_dir, curves)
    summary = summary_table(table, confirm_table, claim_verdict_rows(confirm_runs), default_variant, reach, literal)
    caption = "The paper's claims: the paper's number, ours with its literal reading and with the package's default."
    analysis.write_table(summary, "reproduction_summary", tables, caption=caption, render=render_summary)
    declared, header = spec.declared(), study.STUDY_HEADER.format(profile=prof.name)
    context = dict(confirm_counts=confirm_counts, curves=curves, literal=literal, prof=prof, claims=table)
    # notebooks 05, 09 and 11 write the studies they compute, readme.fill_reproduction the peers'
    studies = {d.document: study.as_document(header, write_study(d, data_dir, figures_dir, **context)) for d in declared}
    final = analysis.final_evals(ev)
    report = REPORT_TEMPLATE.format(
        profile=prof.name,
        facts=facts,
        table=analysis.compact_markdown(table),
        test_episodes=prof.config(exps[0]).test_episodes,
        trend=analysis.compact_markdown(trend_table(ev)),  # the notebook's learning_trend() writes it as a table
        per_seed=analysis.compact_markdown(per_seed),
        tolerance=SIGNATURE_TOLERANCE,
        signatures=analysis.compact_markdown(signature_table.round(3)),
        quorum_pct=f"{study.SEED_QUORUM:.0%}",
        window_pct=f"{TREND_WINDOW:.0%}",
        rising=analysis.RISING,
        share_table=analysis.compact_markdown(share),
        baseline_goal=float(final[(final.experiment == "agent_only_sparse_eps002") & (final.policy == "baseline")].goal_rate.mean()),
        narrow=analysis.compact_markdown(narrow_claims(render_summary(summary))),
        default_variant=default_variant,
        contents=contents(declared),
    )
    # the whole text first, then the writes: a failure above leaves the old files in place. REPRODUCTION.md itself is
    # written once, at the end of the main job, from this body and every notebook's tables (readme.fill_reproduction)
    study.write_study_files(os.path.join(os.path.dirname(report_path(profile, figures_dir)), study.STUDY_DIR), studies)
    with open(os.path.join(tables, study.REPORT_BODY), "w") as f:
        f.write(report)
    return table


def defaults_reach(data_dir: str, default_variant: str) -> Optional[Claim]:
    """The two defaults compared on held-out seeds (:func:`reproduction.defaults_reach_claim`), or None before their runs."""
    (q_profile, q_exp), (ad_profile, ad_exp) = DEFAULTS_PROFILES["q"], DEFAULTS_PROFILES["agent"]
    ad_exp = f"{ad_exp}{profiles.VARIANT_SEP}{default_variant}"
    try:
        frames = [analysis.load_eval(q_profile, [q_exp], data_dir), analysis.load_eval(ad_profile, [ad_exp], data_dir)]
    except (analysis.MissingResultsError, ValueError, FileNotFoundError):
        return None
    return defaults_reach_claim(
        pd.concat(frames, ignore_index=True), profiles.load(q_profile).config(q_exp), profiles.load(ad_profile).config(ad_exp)
    )
