"""Candidate E on held-out seeds (issue 49): profile ``earned_confirm``, judged by decision 0047's goals.

Decision 0047 (docs/decisions/0047-candidate-e-confirmation.md) wrote the systems, budgets and goals before the runs: per
seed, decision 0037's harm budget (:mod:`shadowrl.report.harm_budget`); in wind, a paired gain in 4 of 5 seeds and fewer
deployed crashes than π^b in 5 of 5; everywhere else, no harm in 5 of 5.
"""

from __future__ import annotations

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, harm_budget
from shadowrl.report.harm_budget import HARMS, Goal, no_harm
from shadowrl.report.spec import Count, Spread, Study, Table, Value
from shadowrl.report.study import has_failure_signal, runs_done

PROFILE = "earned_confirm"
SYSTEMS = {
    "lunar_earned_evidence_residual": "lander, wind",
    "lunar_calm_earned_evidence_residual": "lander, calm air",
    "reach_earned_evidence_residual": "reach-avoid, sparse ε=0.02",
    "pendulum_earned_evidence_residual": "Pendulum + PD",
    "mountain_car_earned_evidence_residual": "Mountain Car + energy pumping",
    "cstr_earned_evidence_residual": "CSTR + PI",
}
"""Each experiment's system, in the order of decision 0047's table."""
WIND = "lunar_earned_evidence_residual"
"""The one system with a gain to show."""
GOALS = {WIND: Goal(harms=(), gains=4)}
"""Decision 0047's goals: in wind, a paired gain in 4 of 5 seeds and fewer deployed crashes in 5 of 5; every other
system, no harm in 5 of 5 (:class:`Goal`'s default)."""


def meets(experiment: str, rows: pd.DataFrame) -> str:
    """Decision 0047's goal for one system, on its seeds (the study waits for every run): ``yes`` or ``no``."""
    return "no" if GOALS.get(experiment, Goal()).failed(rows) else "yes"


def harmed(rows: pd.DataFrame, summary: pd.DataFrame) -> dict[str, str]:
    """Per system whose goal failed, which seeds did which harm (the wind goal is met: a failed goal is no harm's)."""
    out = {}
    for e, g in rows[rows.experiment.map(SYSTEMS).isin(set(summary.system[summary["goal met"] == "no"]))].groupby("experiment", sort=False):
        out[SYSTEMS[e]] = "; ".join(f"{h} in seeds {', '.join(map(str, g.seed[did(g)]))}" for h, did in HARMS.items() if did(g).any())
    return out


def verdict(rows: pd.DataFrame, summary: pd.DataFrame) -> str:
    """Decision 0047's verdict, first: E passes only if every system's goal is met; a failed goal names its seeds."""
    if not (where := harmed(rows, summary)):
        raise ValueError(f"{PROFILE}: every goal met, which the shipped runs' is not (reach-avoid's failed)")
    failed = "; ".join(f"{system}: {harm}" for system, harm in where.items())
    return f"**E is not confirmed**: decision 0047's no-harm goal fails on {failed}. The library keeps its default, the episode gate."


def _fewer(g: pd.DataFrame) -> str:
    return f"{int(g['fewer deployed crashes'].sum())} of {len(g)}" if has_failure_signal(PROFILE, g.experiment.iloc[0]) else "— (no failure signal)"


def _gain(g: pd.DataFrame) -> str:  # one decimal on every system (a return's scale): 2e-05 reads +0.0, and + 0.0 drops "-0.0"
    return f"{round(float(g['paired gain'].mean()), 1) + 0.0:+.1f} ({g['paired gain'].std(ddof=0):.1f})"


TABLE = Table(
    "earned_confirm",
    "Candidate E on held-out seeds 5-9: the systems of decision 0047 with runs done.",
    (
        Count("seeds done", len, lambda g: len(profiles.load(PROFILE).config(g.experiment.iloc[0]).seeds)),
        Value(
            "goal",
            lambda g: f"a paired gain in {GOALS[WIND].gains} of 5, fewer crashes in 5 of 5" if g.experiment.iloc[0] == WIND else "no harm in 5 of 5",
        ),
        Value("goal met", lambda g: meets(g.experiment.iloc[0], g)),
        Count("no harm", lambda g: int(no_harm(g).sum())),
        Count("paired gain at 2 s.e.", lambda g: int((g.deployed == "gain").sum())),
        Count("budget held", lambda g: int(g["budget held"].sum())),
        Value("fewer deployed crashes", _fewer),
        Value("paired gain: mean (std over seeds)", _gain),
        Spread("agent share in training (mean ± std)", "agent share (training)", 3),
    ),
)
"""Per system: its runs done, its goal and whether it is met, then the seeds counted by each of the harm budget's conditions."""


def per_seed(rows: pd.DataFrame) -> pd.DataFrame:
    """The per-seed table (:func:`shadowrl.report.harm_budget.render`), with the system first."""
    shown = harm_budget.render(rows, margin="+.3g", gain="+.3g")  # returns differ in scale by 10⁴ (the CSTR's: about -0.02)
    silent = ~rows.experiment.map(lambda e: has_failure_signal(PROFILE, e)).to_numpy()  # Pendulum, Mountain Car, the CSTR
    shown.loc[silent, ["training failures (π^b's)", "fewer deployed crashes (avoided, added)"]] = "—"
    return shown.assign(system=rows.experiment.map(SYSTEMS).to_numpy())[["system", *shown.columns]]


def aim(rows: pd.DataFrame, data_dir: str) -> str:
    """Decision 0047's aim, not a goal: π^c's deployed return in wind against residual RL's, each from its own source."""
    from shadowrl.report import lunar_lander

    wind, spread = rows[rows.experiment == WIND], analysis.format_spread
    peers = lunar_lander.per_seed(lunar_lander.WIND_PROFILE, data_dir)
    residual = peers[peers.experiment == "lunar_residual"]
    theirs = f"residual RL's {spread(residual['return'], 0)} (profile `{lunar_lander.WIND_PROFILE}`, seeds {', '.join(map(str, residual.seed))}, each run's"
    theirs += f" last evaluation on its own test set), where π^b's is {residual['baseline_return'].mean():.0f}"
    ours = (
        f"{spread(wind['deployed return'], 0)} over {len(wind)} seeds (saved models, this test set, where π^b's is {spread(wind['π^b return'], 0)})"
    )
    return f"The aim in wind, not a goal: π^c's deployed return {ours}, against {theirs}. Returns on two test sets compare through π^b's on each."


def fill(data_dir: str, figures_dir: str, **_: object) -> dict[str, str]:
    prof = profiles.load(PROFILE)
    caption = "Candidate E per seed, each run done (issue 49)."
    rows = harm_budget.write_runs(PROFILE, data_dir, figures_dir, "do_no_harm_earned", caption, per_seed, SYSTEMS.get, list(SYSTEMS.values()))
    numbers = TABLE.numbers(({"system": system}, rows[rows.experiment == e]) for e, system in SYSTEMS.items())
    shown = TABLE.write(numbers, figures_dir)
    tasks = {system.split(",")[0]: prof.config(e).test_episodes for e, system in SYSTEMS.items()}  # paired test starts per seed
    starts = "; ".join(f"{n} for {', '.join(t for t, m in tasks.items() if m == n)}" for n in dict.fromkeys(tasks.values()))
    return {
        "profile": PROFILE,
        "progress": runs_done(prof, data_dir),
        "summary": shown.to_markdown(index=False),
        "aim": aim(rows, data_dir),
        "verdict": verdict(rows, numbers),
        "starts": starts,
        "c0": str(harm_budget.C0),
        "sds": f"{harm_budget.FAILURE_SDS:g}",
        "per_seed": per_seed(rows).to_markdown(index=False),
    }


STUDY = Study(
    "study_earned_confirm", (PROFILE,), fill, document="earned_confirm", after="do_no_harm", link="earned control confirmed on held-out seeds"
)
