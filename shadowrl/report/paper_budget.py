"""The paper's readings at the paper's own budget (issue 50, item 4): the literal arms of claims 3-8 and the agent alone
under the paper's reading of DDPG, to 7.8·10⁵ steps on held-out seeds 5-7, by the rules decision 0045
(docs/decisions/0045-paper-budget-runs.md) wrote before the runs: each claim's own rule on the runs' final evaluation
(3 of 3 seeds); and the agent alone against the paper's band at 7.8·10⁵ by the calibration's band rule (decision
0017), as issue 50 asks ("judge a reading also ... at 7.8·10⁵, where the band excludes 0"), written here before its
runs landed. A claim is judged once all its experiments are in; until then the study says how many runs are done and which
command resumes them (a paused run resumes from its committed checkpoint, decision 0049)."""

from __future__ import annotations

from typing import Optional

import pandas as pd

from shadowrl.report import analysis, calibration, study
from shadowrl.report import paper as paper_curves
from shadowrl.report.common import tables_dir
from shadowrl.report.reproduction import CLAIMS
from shadowrl.report.spec import Study

PROFILE = "paper_budget"
AGENT_ALONE = "agent_only_dense_eps02"
"""The agent alone, dense ε = 0.2, without the prefix: read against the paper's Fig. 2 band (decision 0045)."""


def runs(data_dir: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Eval and training rows of every experiment whose seeds are all in, named by its plain experiment."""
    return analysis.complete_rows(PROFILE, data_dir)


def claims_table(final: pd.DataFrame, train_df: pd.DataFrame, curves: Optional[pd.DataFrame]) -> pd.DataFrame:
    """One row per literal claim whose experiments are all in (``final``: their final evaluations): measured, seeds
    where it holds, the paper at 7.8·10⁵, the verdict and the rule."""
    rows = []
    for spec in CLAIMS:
        if spec.reading == "literal" and set(spec.experiments) <= set(final.experiment) and set(spec.experiments) <= set(train_df.experiment):
            row = spec.judge(final, train_df, curves).row()
            rows.append({k: v for k, v in row.items() if k != "paper final"})
    return pd.DataFrame(rows, columns=["claim", "measured", "seeds where it holds", "paper at our budget", "verdict", "rule"])


BAND_COLUMNS = ["seed", "step", "goal rate", "paper", "band", "position"]


def agent_alone_band(final: pd.DataFrame, curves: Optional[pd.DataFrame]) -> pd.DataFrame:
    """The agent alone's goal rate per seed at its last evaluation (``final``) against the paper's band there (mean ± 2
    std, the calibration's band rule), with where it lies; no rows without the paper's curves."""
    if curves is None:
        return pd.DataFrame(columns=BAND_COLUMNS)
    rows = []
    for r in final[(final.experiment == AGENT_ALONE) & (final.policy == "agent")].sort_values("seed").itertuples():
        mean, std, at = paper_curves.paper_value(curves, AGENT_ALONE, "agent", "goal_rate", int(r.timesteps))
        low, high = max(0.0, mean - calibration.BAND_WIDTH * std), min(1.0, mean + calibration.BAND_WIDTH * std)
        position = calibration._position(float(r.goal_rate), low, high)
        rows.append(
            {
                "seed": int(r.seed),
                "step": int(r.timesteps),
                "goal rate": float(r.goal_rate),
                "paper": f"{mean:.2f} ± {std:.2f} ({at / 1e5:g}·10⁵)",
                "band": f"{low:.2f}-{high:.2f}",
                "position": position,
            }
        )
    return pd.DataFrame(rows, columns=BAND_COLUMNS)


def fill(data_dir: str, figures_dir: str, curves: Optional[pd.DataFrame] = None, **_: object) -> dict[str, str]:
    """``tables/paper_budget_claims`` and ``tables/paper_budget_agent_alone``, and the template's values."""
    eval_df, train_df = runs(data_dir)
    final = analysis.final_evals(eval_df) if len(eval_df) else eval_df
    claims, band = claims_table(final, train_df, curves), agent_alone_band(final, curves)
    tables = tables_dir(figures_dir)
    analysis.write_table(claims, "paper_budget_claims", tables, caption="The literal claims at the paper's budget (7.8·10⁵ steps, seeds 5-7).")
    analysis.write_table(band, "paper_budget_agent_alone", tables, caption="The agent alone at 7.8·10⁵ against the paper's band.")
    none = "No claim has all its experiments in yet."
    return {
        "progress": study.waiting(data_dir, PROFILE) or "Every run is in.",
        "claims": claims.drop(columns=["rule"]).to_markdown(index=False) if len(claims) else none,
        "band": band.to_markdown(index=False, floatfmt=".2f") if len(band) else "Not every seed of the agent alone is in yet.",
        "rules": "\n".join(f"- {c.rstrip('.')}: {r}." for c, r in zip(claims.claim, claims.rule)),
    }


STUDY = Study(
    "study_paper_budget",
    (),  # the study renders its rules and progress before its first run: fill reads what is in
    fill,
    shipped_only=True,
    document="paper_budget",
    after="more_claims",
    link="the paper's readings at its own budget",
)
