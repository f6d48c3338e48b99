"""The agent-decision screening (issue 12): each variant against the shipped runs read at the same step.

A study profile with ``variants`` (``ad_screen``) trains each covered experiment once per variant,
named ``EXPERIMENT-VARIANT``. The control of a run is the shipped ``reduced`` run of the same
experiment and seed, truncated at the study's budget: DDPG on CPU is deterministic, so that is
exactly the run the study would have made without the variant. The criterion is fixed in
decision 0009 (docs/decisions/0009-agent-decision-screening.md) and implemented here; the analysis
reads files and never trains.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.reproduction import claims
from shadowrl.report.spec import Count, Spread, Table, Value
from shadowrl.report.study import eval_rows, frozen_at, progress, waiting

SCREEN_PROFILE = "ad_screen"
CONTROL = "control (reduced, same seeds and step)"
RANKED = ("agent_decision_dense_eps02", "agent_decision_sparse_eps002_lam2")
"""The experiments in which the paper's pi^c learns; the criterion's k counts runs of these."""
QUALIFY_K = 3
"""A variant qualifies for confirmation with k >= 3 of the 6 ranked runs (and k above the control's)."""
PROBE_SEED = 0
"""Stage 1 of the staged screen: each variant's ranked runs of seed 0 (decision 0010 (docs/decisions/0010-staged-screening-probe-first.md))."""
AD_CLAIMS = ("collapses to π^b", "π^c beats π^b with over 90 %", "λ=2 makes sparse")
"""Start of the claim texts of the three agent-decision claims (see :mod:`shadowrl.report.reproduction`)."""


def load_study(study: str = "ad_screen", data_dir: str = "data", control: str = "reduced") -> pd.DataFrame:
    """Eval rows of every finished study run (:func:`shadowrl.report.study.eval_rows`) and of its control: the
    ``control`` profile's runs of the same experiments and seeds, up to the study's step budget."""
    prof = profiles.load(study)
    budget = max(prof.config(n).total_steps for n in prof.names())
    seeds = sorted({s for n in prof.names() for s in prof.config(n).seeds})
    ctrl = analysis.load_eval(control, list(prof.experiments), data_dir)
    ctrl = ctrl[ctrl.seed.isin(seeds) & (ctrl.timesteps <= budget)].assign(variant=CONTROL)
    return pd.concat([ctrl, eval_rows(prof, data_dir)], ignore_index=True)


def per_run(study_df: pd.DataFrame) -> pd.DataFrame:
    """One row per (variant, experiment, seed): final step, delta = pi^c - pi^b goal rate, agent share, frozen."""
    rows = []
    for (variant, exp, seed), g in study_df.groupby(["variant", "experiment", "seed"], sort=False):
        c = g[g.policy == "combined"].sort_values("timesteps")
        b = g[g.policy == "baseline"].sort_values("timesteps")
        last = c.iloc[-1]
        at = frozen_at(c.agent_share)
        at_baseline, taken_over = at == 0.0, at == 1.0
        since = None
        if at_baseline or taken_over:  # the first evaluation from which the share never left its frozen value
            moved = (c.agent_share != c.agent_share.iloc[-1]).to_numpy()
            since = int(c.timesteps.iloc[int(np.flatnonzero(moved)[-1]) + 1]) if moved.any() else int(c.timesteps.iloc[0])
        rows.append(
            {
                "variant": variant,
                "experiment": exp,
                "seed": int(seed),
                "step": int(last.timesteps),
                "goal_rate": float(last.goal_rate),
                "baseline_goal_rate": float(b.goal_rate.iloc[-1]),
                "delta": float(last.goal_rate - b.goal_rate.iloc[-1]),
                "agent_share": float(last.agent_share),
                "frozen": at_baseline or taken_over,
                "frozen_at": "π^b" if at_baseline else "agent" if taken_over else "",
                "frozen_since": since,
            }
        )
    return pd.DataFrame(rows)


def compact_stages(table: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """The summary with each stage cut to its name ("out of reach", ...), and the reasons it held in
    brackets as a list, one line per distinct reason with the variants it applies to: the full stage
    text makes a table too wide to read in a report."""
    short = table.stage.str.split(" (", n=1, regex=False)
    reasons: dict[str, list[str]] = {}
    for variant, parts in zip(table.variant, short):
        if len(parts) == 2:
            reasons.setdefault(f"{parts[0]}: {parts[1].removesuffix('; not run further').removesuffix(')')}", []).append(variant)
    lines = "\n".join(f"- {reason}: {', '.join(f'`{v}`' for v in variants)}." for reason, variants in reasons.items())
    return table.assign(stage=short.str[0]), lines


def stage(runs: pd.DataFrame, expected_runs: int) -> str:
    """Where a variant stands in the staged screen, from its per-run rows (:func:`per_run`), before the skips of
    :func:`_out_of_reach`."""
    if len(runs) >= expected_runs:
        return "complete"
    probe = runs[runs.experiment.isin(RANKED) & (runs.seed == PROBE_SEED)]
    if len(probe) < len(RANKED):
        return f"probe running ({len(probe)} of {len(RANKED)})"
    passed = int((probe.delta > 0).sum())
    if passed == 0:
        return f"dropped at the probe (0 of {len(RANKED)} above π^b)"
    return f"passed the probe ({passed} of {len(RANKED)}); stage 2: {len(runs)} of {expected_runs} runs"


K, FROZEN, SHARE, MEAN_DELTA = "k (ranked runs above π^b)", "frozen runs", "agent share (all runs)", "mean Δ goal rate (ranked)"
"""The summary's counts (each with its ``of`` column), spread (with its ``std``) and the criterion's last tie-break."""
SUMMARY_COLUMNS = ["variant", "stage", "runs", K, FROZEN, "frozen at π^b / agent", MEAN_DELTA, "qualifies"]
"""The columns of :func:`render_summary` that REPRODUCTION.md and scripts/choose_ad_variants.py show (the notebook shows all)."""


def _ranked(g: pd.DataFrame) -> pd.DataFrame:
    return g[g.experiment.isin(RANKED)]


SUMMARY = Table(
    "screening_PROFILE",  # written under the study's name, with a caption carrying its progress note (report)
    "",
    (
        Count(K, lambda g: (_ranked(g).delta > 0).sum(), lambda g: len(_ranked(g))),
        Count(FROZEN, lambda g: g.frozen.sum()),
        # the two failure modes apart: deferring for good (share 0) and taking over for good (share 1), shown "a / b"
        Value(
            "frozen at π^b", lambda g: int((g.frozen_at == "π^b").sum()), shown=lambda r: f"{int(r['frozen at π^b'])} / {int(r['frozen at agent'])}"
        ),
        Value("frozen at agent", lambda g: int((g.frozen_at == "agent").sum())),
        Value(MEAN_DELTA, lambda g: round(float(_ranked(g).delta.mean()), 3)),
        Spread(SHARE, "agent_share"),
        Value(
            "per run Δ (dense | sparse λ=0 | sparse λ=2)",
            lambda g: " | ".join(
                ", ".join(f"{d:+.2f}" for d in g[g.experiment == e].sort_values("seed").delta)
                for e in ("agent_decision_dense_eps02", "agent_decision_sparse_eps002", "agent_decision_sparse_eps002_lam2")
            ),
        ),
    ),
    hidden=("frozen at agent",),
    labels=(("frozen at π^b", "frozen at π^b / agent"),),
)
"""One row per variant of the screen (and its control), keyed by the variant, its stage and its runs done."""


def summary(study_df: pd.DataFrame, expected_runs: int) -> pd.DataFrame:
    """One row per variant (:data:`SUMMARY`, with ``qualifies``) as numbers.

    Ranked by the pre-declared criterion: k, then fewer frozen runs, then mean delta over the ranked runs;
    only a complete variant (``expected_runs`` runs) can qualify. Every variant of the closed screen has runs.
    """
    runs = per_run(study_df)
    groups = runs.groupby("variant", sort=False)
    df = SUMMARY.numbers(({"variant": v, "stage": "control" if v == CONTROL else stage(g, expected_runs), "runs": len(g)}, g) for v, g in groups)
    control_k = int(df.loc[df.variant == CONTROL, K].iloc[0]) if (df.variant == CONTROL).any() else 0
    complete = df.runs == expected_runs
    df["qualifies"] = [bool(c and k >= QUALIFY_K and k > control_k and v != CONTROL) for c, k, v in zip(complete, df[K], df.variant)]
    df["stage"] = _out_of_reach(df, runs, expected_runs, study_df.experiment.nunique())
    # Complete variants first (only they are ranked by the criterion), then the control, then the rest.
    order = [0 if c and v != CONTROL else 1 if v == CONTROL else 2 for c, v in zip(complete, df.variant)]
    df = df.assign(_group=order).sort_values(["_group", K, FROZEN, MEAN_DELTA], ascending=[True, False, True, False], kind="stable")
    return df.drop(columns="_group").reset_index(drop=True)


def k_text(row: "pd.Series") -> str:
    """A summary row's k as read: "k of n"."""
    return analysis.count_text(row[K], row[K + analysis.OF])


render_summary = SUMMARY.render
""":func:`summary` as read (notebook 09, scripts/choose_ad_variants.py)."""


def _out_of_reach(df: pd.DataFrame, runs: pd.DataFrame, expected: int, n_experiments: int) -> list[str]:
    """The stage column with the exact skip applied (decision 0010 (docs/decisions/0010-staged-screening-probe-first.md), "Runs that cannot change the choice").

    Once a complete variant qualifies with k = L, an open variant that can at most reach k < L can be neither
    the choice nor a tied second, so its missing runs are skipped; its stage names the bound. And once two
    complete variants qualify with k = L, an open variant whose ranked runs are all done (so its mean delta is
    final) and which ranks below the second of them on the tie-breaks (frozen runs, which can only grow, then
    mean delta) can no longer enter the choice either ("Tie-breaks that are already decided").
    """
    if not df.qualifies.any():
        return list(df.stage)
    leader_k = int(df.loc[df.qualifies, K].max())
    ranked_expected = expected * len(RANKED) // max(n_experiments, 1)
    tied = df[df.qualifies & (df[K] == leader_k)].sort_values([FROZEN, MEAN_DELTA], ascending=[True, False], kind="stable")
    second = tied.iloc[1] if len(tied) >= 2 else None
    out = []
    for variant, stage_now, k, frozen, delta in zip(df.variant, df.stage, df[K], df[FROZEN], df[MEAN_DELTA]):
        open_ = stage_now.startswith(("passed the probe", "probe running"))
        ranked_done = len(_ranked(runs[runs.variant == variant]))
        bound = k + ranked_expected - ranked_done  # the highest k it can still reach: every missing ranked run above π^b
        if open_ and bound < leader_k:
            stage_now = f"out of reach (at most k = {bound} of {ranked_expected}, below the complete leader's {leader_k}); not run further"
        elif open_ and second is not None and ranked_done == ranked_expected and (frozen, -delta) > (second[FROZEN], -second[MEAN_DELTA]):
            stage_now = (
                f"out of reach (k = {bound} of {ranked_expected} and a final mean Δ of {delta:.3f}, below "
                f"`{second.variant}`, the second complete variant at that k: {second[MEAN_DELTA]:.3f} with "
                f"{second[FROZEN]} frozen runs); not run further"
            )
        out.append(stage_now)
    return out


def run_table(study_df: pd.DataFrame) -> pd.DataFrame:
    """Every run of the screen and its control at the study's budget: the numbers behind the summary."""
    runs = per_run(study_df)
    runs = runs.assign(
        frozen_since=[f"{int(v):,}" if pd.notna(v) else "" for v in runs.frozen_since],
        agent_share=runs.agent_share.round(2),
        delta=runs.delta.round(2),
    )
    return runs[["variant", "experiment", "seed", "step", "goal_rate", "delta", "agent_share", "frozen_at", "frozen_since"]]


def claim_verdict_rows(study_df: pd.DataFrame) -> pd.DataFrame:
    """Per variant and agent-decision claim judged on its runs: the verdict and the seeds where it holds (k of n)."""
    rows = []
    for variant, g in study_df.groupby("variant", sort=False) if len(study_df) else ():  # none without the runs (a smoke regeneration)
        table = pd.DataFrame([c.row() for c in claims(g.drop(columns="variant"), pd.DataFrame(columns=["experiment"]))])
        for start in AD_CLAIMS:
            hit = table[table.claim.str.contains(start, regex=False)]
            if len(hit):
                rows.append(
                    {"variant": variant, "claim": hit.claim.iloc[0], "verdict": hit.verdict.iloc[0], "seeds": hit["seeds where it holds"].iloc[0]}
                )
    return pd.DataFrame(rows, columns=["variant", "claim", "verdict", "seeds"])


STOPPED = "not run (the staged screen stopped this variant earlier)"
"""A claim of the closed screen whose experiments a variant has no run of: the staged rule stopped the variant before
them (dropped at the probe, or out of reach: its runs could not change the choice)."""


def claim_verdicts(study_df: pd.DataFrame, missing: str) -> pd.DataFrame:
    """Per variant, the three agent-decision claims judged per seed at the study's budget, as read: "verdict (k of n)".

    Both studies are closed, so a claim whose experiments a variant has no run of says why: ``missing`` is
    :data:`STOPPED` in the screen, :data:`~shadowrl.report.reproduction.NOT_IN_SCOPE` in the confirmation (every run its
    variants plan is done: a variant never planned for that claim's runs)."""
    rows: dict[str, dict[str, str]] = {}
    for r in claim_verdict_rows(study_df).itertuples(index=False):
        rows.setdefault(r.variant, {"variant": r.variant})[r.claim] = f"{r.verdict} ({r.seeds})"
    return pd.DataFrame(list(rows.values())).fillna(missing)


def study_summary(prof: profiles.Profile, data_dir: str) -> tuple[pd.DataFrame, str, pd.DataFrame]:
    """``(summary, note, study rows)`` of the closed screen: the runs it made (the rest cannot change its choice); a
    :class:`shadowrl.report.analysis.MissingResultsError` without the control runs."""
    df = load_study(prof.path, data_dir)
    table = summary(df, expected_runs=len(prof.experiments) * len(prof.config(prof.names()[0]).seeds))
    done, total = progress(prof, data_dir)
    return table, f"{done} of {total} runs of study {prof.name!r} are done; the staged screen is finished (the rest are skipped)", df


def report(study: str, data_dir: str, figures_dir: str) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str]:
    """``(summary, verdicts, runs, note)`` of the screen, written as tables with its readings, and a figure of per-seed curves."""
    from shadowrl.report import plots

    prof = profiles.load(study)
    if wait := waiting(data_dir, prof.name):  # the screen is not in this data folder (a smoke regeneration): its one line
        return pd.DataFrame(), pd.DataFrame(), pd.DataFrame(), wait
    table, note, df = study_summary(prof, data_dir)
    verdicts, runs = claim_verdicts(df, STOPPED), run_table(df)
    readings = readings_table(study, table)
    for suffix, shown, caption, render in (
        ("_runs", runs, f"Screening {prof.name}, run by run ({note}).", None),
        ("", table, f"Screening {prof.name}: {note}. Criterion in docs/decisions.md.", render_summary),
        ("_claims", verdicts, f"Agent-decision claims per variant, judged per seed ({note}).", None),
        ("_readings", readings, f"The issue's readings: the variants that carry each, and whether it is finished ({note}).", None),
    ):
        analysis.write_table(shown, f"screening_{prof.name}{suffix}", tables_dir(figures_dir), caption=caption, render=render)
    title = f"Screening {prof.name} ({max(prof.config(n).total_steps for n in prof.names()):,} steps): π^c per run\n{note}"
    stages = {r.variant: short_stage(r.stage, k_text(r)) for _, r in table.iterrows()}
    plots.save_figure(plots.variant_grid(df, list(prof.experiments), title, CONTROL, stages=stages), f"screening_{prof.name}", figures_dir)
    return table, verdicts, runs, note


READINGS: tuple[tuple[str, Callable[[dict], bool]], ...] = (
    ("1 probability reading (Bernoulli execution in training)", lambda f: f.get("decision_rule") == "bernoulli"),
    ("2 labelled baseline transitions (and a longer prefix)", lambda f: bool(f.get("store_prefix")) or "t_train" in f),
    ("3 exploration noise of its own on the decision entry", lambda f: f.get("decision_noise") is not None),
    ("4 mapping (truncation) and η", lambda f: f.get("decision_map") == "clip" or "eta" in f),
    ("5 the SB3 2.0-2.2 defaults", lambda f: f.get("train_freq_unit") == "episode"),
    ("6 a gradient fix for bounded outputs (inverted gradients)", lambda f: f.get("decision_gradient", "plain") != "plain"),
    ("7 clipped double Q (TD3, or two critics with the min)", lambda f: f.get("algo") == "td3" or f.get("n_critics") == 2),
    ("8 obs_rescale", lambda f: bool(f.get("obs_rescale"))),
)
"""The issue's eight readings, each recognised from a variant's fields (a variant may carry several)."""


def readings_table(study: str, table: pd.DataFrame) -> pd.DataFrame:
    """One row per reading of the issue: the variants that carry it and where each ended in the staged screen; a
    reading is finished where some variant carrying it is complete or dropped at the probe (measured), or out of
    reach (excluded, its bound the reason): each is, in the closed screen."""
    if table.empty:  # the screen is not in the data folder (a smoke regeneration)
        return pd.DataFrame()
    stages = {r.variant: (r.stage, short_stage(r.stage, k_text(r))) for _, r in table.iterrows()}
    rows = []
    for reading, carries in READINGS:
        variants = [v for v, fields in profiles.load(study).variants.items() if carries(fields)]
        finished = [v for v in variants if v in stages and stages[v][0].startswith(FINISHED_STAGES)]
        if not finished:
            raise ValueError(f"the screen is closed, yet no variant carrying reading {reading!r} is finished: {', '.join(variants) or 'none'}")
        rows.append(
            {
                "reading": reading,
                "variants (stage)": "; ".join(f"{v} ({stages[v][1]})" for v in variants),
                "finished (measured, or excluded with its reason)": f"yes: {len(finished)} of {len(variants)} variants",
            }
        )
    return pd.DataFrame(rows)


FINISHED_STAGES = ("complete", "dropped", "out of reach")
"""The stages in which a variant needs no more runs."""


def short_stage(stage: str, k: str) -> str:
    """A few words for a figure: where a variant ended in the closed screen (``stage`` and ``k`` from :func:`summary`)."""
    if stage == "complete":
        return f"complete, k = {k}"
    for start in ("control", "dropped at the probe", "out of reach"):
        if stage.startswith(start):
            return start
    raise ValueError(f"the screen is closed: no variant ends at stage {stage!r}")


def screen_finished(table: pd.DataFrame) -> bool:
    """Every variant of the staged screen is complete, dropped at the probe or out of reach (the table of :func:`summary`)."""
    variants = table[table.stage != "control"]
    return bool(len(variants)) and bool(variants.stage.str.startswith(FINISHED_STAGES).all())


def choose(table: pd.DataFrame) -> list[str]:
    """The variant(s) to confirm, by the rule in docs/decisions.md: the best qualifying variant by the ranking,
    and the second as well only if it qualifies with the same k (a tie on the primary metric)."""
    if not screen_finished(table):
        raise ValueError(
            "the screen is not finished: every variant must be complete, dropped at the probe or out of reach "
            f"(still open: {', '.join(table[~table.stage.str.startswith(('control', *FINISHED_STAGES))].variant)})"
        )
    qualified = table[table.qualifies]
    if qualified.empty:
        return []
    k = qualified[K]
    return list(qualified.variant.iloc[:2]) if len(qualified) > 1 and k.iloc[0] == k.iloc[1] else [qualified.variant.iloc[0]]


def final_choice(table: pd.DataFrame) -> Optional[list[str]]:
    """:func:`choose` once the screen is finished (``[]``: nothing qualifies); None while it is still open."""
    return choose(table) if screen_finished(table) else None
