"""The library's defaults on a system this package did not design: profile ``own_system`` (Pendulum + a PD controller).

Reads the runs and applies the rule written before them (decision 0018 (docs/decisions/0018-library-defaults-rule.md)): a form
*serves* a system when its π^c ends at or above π^b in at least 4 of 5 seeds (here: mean test return, the last
``eval.csv`` row). Also says, per arm, whether its decision froze (test-set agent share 0 or 1 at each of the
last three evaluations), the failure the paper's reading shows on reach-avoid.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, screening
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import sentences, template
from shadowrl.report.spec import Count, PerSeed, Spread, Study, Table, Value
from shadowrl.report.study import frozen_at, quorum, run_file, runs_done

PROFILE = "own_system"
ARMS = {
    "pendulum_agent_decision_ddpg_twin": ("agent decision", "AgentDecisionDDPG (default preset)"),
    "pendulum_agent_decision_td3": ("agent decision", "AgentDecisionTD3 (default preset)"),
    "pendulum_agent_decision_paper": ("agent decision", 'the paper\'s reading (preset="paper")'),
    "pendulum_q_switch": ("Q switch", "ShadowDDPG (default preset)"),
    "pendulum_q_switch_plain": ("Q switch", 'the paper\'s plain rule (preset="paper")'),
    "pendulum_agent_only": ("none", "π^a alone (same prefix)"),
}


def per_seed(data_dir: str) -> pd.DataFrame:
    """One row per done run: the deployed policy's final return, π^b's, the agent share and whether it froze."""
    prof = profiles.load(PROFILE)
    rows = []
    for experiment, seed, path in analysis.done_runs(prof, data_dir):
        ev = run_file(path, "eval.csv")
        deployed = "agent" if experiment == "pendulum_agent_only" else "combined"
        mine = ev[ev.policy == deployed].sort_values("timesteps")
        base = ev[ev.policy == "baseline"].sort_values("timesteps")
        last = mine.iloc[-1]
        frozen = deployed == "combined" and frozen_at(mine.agent_share) is not None
        rows.append((experiment, seed, float(last.return_mean), float(base.iloc[-1].return_mean), float(last.agent_share), frozen))
    return pd.DataFrame(rows, columns=["experiment", "seed", "return", "baseline return", "agent share", "frozen"])


TABLE = Table(
    "own_system",
    "The library's defaults and the paper's readings on Pendulum + PD.",
    (
        Spread("deployed return", "return", 0),
        PerSeed("return", ".0f"),
        Value("π^b return", lambda g: g["baseline return"].mean(), 0),
        Count("seeds at or above π^b", lambda g: (g["return"] >= g["baseline return"]).sum()),
        Count("frozen seeds", lambda g: g.frozen.sum()),
        Spread("agent share", "agent share"),
    ),
    counted=("seeds",),
)
"""Per arm, after its seeds done of planned: deployed return (mean, std and per seed), π^b, seeds at or above π^b,
frozen seeds, the agent's share."""


@dataclass(frozen=True)
class Judgement:
    """One form on one system, by the pre-declared rule: whether it ``served``, and the counts behind it. The rule reads
    ``served``; the documents print it whole: "serves (5 of 5 seeds at or above π^b)"."""

    served: bool
    detail: str

    def __str__(self) -> str:
        return f"{'serves' if self.served else 'does not serve'} ({self.detail})"


def judge(runs: pd.DataFrame, experiment: str) -> Judgement:
    """One arm of :func:`per_seed`'s runs on Pendulum + PD, by the pre-declared rule."""
    g = runs[runs.experiment == experiment]
    expected = len(profiles.load(PROFILE).config(experiment).seeds)
    k = int((g["return"] >= g["baseline return"]).sum())
    return Judgement(k >= quorum(expected), f"{k} of {expected} seeds at or above π^b")


CANDIDATES = {
    "AgentDecisionDDPG": ("twin_min_invert_linear", "pendulum_agent_decision_ddpg_twin"),
    "AgentDecisionTD3": ("td3_invert_linear", "pendulum_agent_decision_td3"),
}
"""The two candidate defaults: their ``ad_confirm`` variant (reach-avoid) and their ``own_system`` experiment."""
FIG3 = screening.RANKED
"""The reach-avoid experiments the paper plots in Fig. 3 (those the screening ranks): a form serves reach-avoid if it serves both."""


def judge_reach_avoid(counts: pd.DataFrame, variant: str) -> Judgement:
    """One ``ad_confirm`` variant on reach-avoid: it serves if it serves both Fig. 3 experiments (``counts``: per variant
    and experiment, the seeds done and above π^b, :func:`shadowrl.report.variant_confirmation.seed_counts`)."""
    rows = counts[counts.variant == variant]
    above = {experiment: int(rows[rows.experiment == experiment].above.sum()) for experiment in FIG3}
    return Judgement(all(k >= quorum(5) for k in above.values()), "; ".join(f"{e}: {k} of 5" for e, k in above.items()))


def default_rule(runs: pd.DataFrame, counts: pd.DataFrame) -> tuple[list[str], str, str]:
    """Per candidate, whether it serves each system (``runs``: :func:`per_seed`; ``counts``: the ``ad_confirm`` seed
    counts, :func:`shadowrl.report.variant_confirmation.seed_counts`); the rule's sentence (``templates/own_system_rule.md``),
    which says that the fix does not need TD3 (issue 25); and the class the README's example must use. Without the runs
    (a data folder without the studies) no form serves, and the rule keeps ``AgentDecisionTD3``."""
    lines, served = [], {}
    for name, (variant, experiment) in CANDIDATES.items():
        reach_avoid, pendulum = judge_reach_avoid(counts, variant), judge(runs, experiment)
        lines.append(f"`{name}`: reach-avoid (held-out, Fig. 3 experiments) {reach_avoid}; Pendulum + PD {pendulum}")
        served[name] = reach_avoid.served and pendulum.served
    if served["AgentDecisionTD3"] and not served["AgentDecisionDDPG"]:  # the studies are closed: in their runs the DDPG form serves both systems
        raise ValueError(f"{PROFILE} and ad_confirm are closed: in their runs AgentDecisionDDPG serves every system judged; these are not their runs")
    cls = "AgentDecisionDDPG" if served["AgentDecisionDDPG"] else "AgentDecisionTD3"
    return lines, sentences("own_system_rule")[cls], cls


def fill(data_dir: str, figures_dir: str, confirm_counts: pd.DataFrame, **_: object) -> dict[str, str]:
    """The template's values, with the table and its summary (``tables/own_system_summary.md``) written;
    ``confirm_counts``: the ``ad_confirm`` seed counts the default rule also reads."""
    prof = profiles.load(PROFILE)
    status = runs_done(prof, data_dir)  # every run is in: the study waits for them (``write_study``)
    runs = per_seed(data_dir)
    groups = []
    for experiment, (switch, label) in ARMS.items():
        g = runs[runs.experiment == experiment]
        groups.append(({"switch": switch, "arm": label, **analysis.count_cells("seeds", len(g), len(prof.config(experiment).seeds))}, g))
    shown = TABLE.write(TABLE.numbers(groups), figures_dir).to_markdown(index=False)
    rule, choice, _ = default_rule(runs, confirm_counts)
    verdicts = "\n".join(f"- {label}: {judge(runs, experiment)}" for experiment, (_, label) in ARMS.items() if experiment != "pendulum_agent_only")
    with open(os.path.join(tables_dir(figures_dir), "own_system_summary.md"), "w") as f:
        f.write(template("own_system_summary").format(status=status, table=shown, verdicts=verdicts, choice=choice))
    return {"status": status + ".", "table": shown, "verdicts": verdicts, "rule": "\n".join(f"- {line}" for line in rule), "choice": choice}


STUDY = Study("own_system", (PROFILE,), fill, (TABLE,), document="defaults", link="the library's defaults on Pendulum", after="more_claims")
"""REPRODUCTION.md's section on the library's defaults beside the paper's readings on Pendulum + PD."""


def chosen_variant(data_dir: str, counts: pd.DataFrame) -> str:
    """The ``ad_confirm`` variant of the class :func:`default_rule` makes the default: the form the reports call "the
    package's default" (without the runs in ``data_dir``, no form serves, and the rule keeps `AgentDecisionTD3`)."""
    _, _, cls = default_rule(per_seed(data_dir), counts)
    return CANDIDATES[cls][0]
