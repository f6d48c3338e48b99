"""Control earned from returns actually flown (issue 49): the candidates' choice runs on the lander's seeds 0-2, in both airs.

The candidates and their choice rule were written before the runs (decision 0037
(docs/decisions/0037-control-earned-from-returns.md), and decision 0044 for D and E); each seed is read by the harm
budget (:mod:`shadowrl.report.harm_budget`). The study is closed: the rule chose E.
"""

from __future__ import annotations

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import harm_budget
from shadowrl.report.harm_budget import HARMS, Goal
from shadowrl.report.paths import template

PROFILE = "earned_choice"
WIND_SEEDS = 3  # the choice seeds in wind
GOALS = {"calm air": Goal(), "wind": Goal(("a paired deployed loss", "failure harm"), gains=2)}
"""The choice rule per air: calm, no harm in every seed; wind, no paired loss and no failure harm in every seed (the
budget is not read there), a paired gain in 2 of the 3 seeds and fewer deployed crashes than π^b in each."""


def air(experiment: str) -> str:
    return "calm air" if "_calm_" in experiment else "wind"


def candidate(experiment: str) -> str:
    """``lunar_calm_earned_risk_handover`` -> ``risk_handover``."""
    return experiment.split("earned_", 1)[1]


CANDIDATES = {
    "episode_gate": "A, the episode gate on a measured worst case",
    "risk_handover": "B, the risk-triggered handover",
    "gate_risk": "C, both",
    "risk_residual": "D, the risk-triggered handover over the residual proposal",
    "evidence_residual": "E, the residual proposal once π^b has failed 20 times",
}
"""The candidates in the rule's order: A-C of decision 0037, D and E of decision 0044
(docs/decisions/0044-residual-earned-candidates.md)."""


def passes(rows: pd.DataFrame) -> dict[str, bool]:
    """:data:`GOALS` per air, on complete seeds."""
    return {where: not GOALS[where].failed(g) for where, g in rows.groupby(rows.experiment.map(air))}


def calm_failures(rows: pd.DataFrame) -> str:
    """What already fails the rule, as words: wind seeds without a gain beyond what the rule can spare or without fewer
    deployed crashes, and calm-air seeds with a breached budget, failure harm or a paired loss (every calm seed must pass)."""
    calm, wind = (rows[rows.experiment.map(air) == where] for where in ("calm air", "wind"))
    why, gains = [], GOALS["wind"].gains
    if (wind.deployed != "gain").sum() > WIND_SEEDS - gains:
        why.append(f"{int((wind.deployed != 'gain').sum())} wind seeds show no paired gain, where the rule needs a gain in {gains} of {WIND_SEEDS}")
    if len(wind) and not wind["fewer deployed crashes"].all():
        missed = int((~wind["fewer deployed crashes"].astype(bool)).sum())
        why.append(f"{missed} of {len(wind)} wind seeds show no fewer deployed crashes than π^b, where the rule needs every seed")
    words = {"the training budget broke": "the budget breached", "failure harm": "failure harm", "a paired deployed loss": "a paired loss"}
    did = pd.DataFrame({said: HARMS[harm](calm).to_numpy(bool) for harm, said in words.items()})
    why += [f"calm seed {seed} shows {' and '.join(did.columns[bad])}" for seed, bad in zip(calm.seed, did.to_numpy()) if bad.any()]
    return "; ".join(why)


def choice(rows: pd.DataFrame) -> str:
    """By the rule, in the order A-E, on the runs made (a candidate the rule put out ran no more): the first candidate
    that passes both airs. The study is closed and chose one; the rule's fallbacks (the first safe candidate, else the
    negative result) were never reached, so a table where nothing passes is an error."""
    for name in CANDIDATES:
        ok = passes(rows[rows.experiment.map(candidate) == name])
        if ok.get("calm air") and ok.get("wind"):
            return name
    raise ValueError(f"profile {PROFILE}: no candidate passes both airs, but the closed study chose one; is the table its own?")


def choice_text(rows: pd.DataFrame) -> str:
    """The choice as a sentence, with the return budget in wind beside it (the rule's wind conditions do not read it;
    decision 0043 (docs/decisions/0043-default-gate-declared-worst-case.md))."""
    name = choice(rows)
    wind = rows[(rows.experiment.map(candidate) == name) & (rows.experiment.map(air) == "wind")]
    return (
        f"**{CANDIDATES[name].split(',')[0]} passes the rule**; its confirmation on held-out seeds 5-9 (decision 0047) decides whether "
        f"it becomes the default. Its training return held the budget in {int(wind['budget held'].sum())} of {len(wind)} wind seeds, "
        "which the rule's wind conditions do not read."
    )


def render(rows: pd.DataFrame) -> pd.DataFrame:
    """The choice runs as read: candidate and air, then the harm budget per seed."""
    shown = harm_budget.render(rows)
    shown.insert(0, "air", rows.experiment.map(air).to_numpy())
    shown.insert(0, "candidate", rows.experiment.map(lambda e: CANDIDATES[candidate(e)].split(",")[0]).to_numpy())
    return shown


def section(data_dir: str, figures_dir: str) -> str:
    """The candidates' choice runs: the table, the figure and the rule's reading."""
    caption = "Earned-control candidates on the lander's choice seeds (issue 49)."
    rows = harm_budget.write_runs(
        PROFILE, data_dir, figures_dir, PROFILE, caption, render, lambda e: f"{CANDIDATES[candidate(e)].split(',')[0]}, {air(e)}"
    )
    prof = profiles.load(PROFILE)
    lines = []
    for name, label in CANDIDATES.items():
        mine = rows[rows.experiment.map(candidate) == name]
        if len(mine) == sum(len(prof.config(e).seeds) for e in prof.names() if candidate(e) == name):  # both airs, every seed
            reading = "; ".join(f"{where}: {'passes' if ok else 'fails'}" for where, ok in passes(mine).items())
        else:  # the rule put it out before its last runs
            reading = f"**fails** already: {calm_failures(mine)}"
        lines.append(f"- {label}: {reading}.")
    reading = "\n".join(lines) + "\n\n" + choice_text(rows)
    return "\n" + template(PROFILE).format(
        alpha=harm_budget.ALPHA, c0=harm_budget.C0, profile=PROFILE, reading=reading, table=render(rows).to_markdown(index=False)
    )


__all__ = ["choice", "choice_text", "passes", "render", "section"]
