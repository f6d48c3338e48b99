"""Notebook 11: shadow mode on Gymnasium's lunar lander, flown by Gymnasium's heuristic pilot (issue 27).

Reads the profiles ``lunar_lander`` (wind: five arms), ``lunar_lander_calm`` (calm air: plain RL and the two shadow
arms), ``lunar_choice`` (seeds 0-2, the calm runs that decide whether the shown runs need a fix) and ``lunar_fix`` (the
fix candidates on those seeds). The study is closed: a state only other runs could reach (the choice rule holding, a
candidate neither out nor passing, a record with the old counterfactual) is an error that says so. The claims and their
rules are decision 0021 (docs/decisions/0021-lunar-lander.md), written before the runs; verdicts use
:class:`shadowrl.report.reproduction.Claim` (4 of 5 seeds). Every number is read from the runs' ``eval.csv`` (final
test-set evaluation) and ``train.csv`` (training episodes, each with π^b's counterfactual from the same reset).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Any, Callable, Optional

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis, study
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import sentences, template
from shadowrl.report.reproduction import Claim
from shadowrl.report.spec import Beside, PerSeed, Rows, Spread, Table, Value
from shadowrl.report.study import final_rows, run_file, stopped_crashes, stopped_runs, waiting

WIND_PROFILE, CALM_PROFILE, CHOICE_PROFILE, FIX_PROFILE = "lunar_lander", "lunar_lander_calm", "lunar_choice", "lunar_fix"
PROFILES = (CHOICE_PROFILE, FIX_PROFILE, WIND_PROFILE, CALM_PROFILE)
"""The study's profiles, in the order its section lists them."""
SHADOW_ARMS = {"lunar_q_switch": "Q switch (default rule)", "lunar_agent_decision": "agent decision (AgentDecisionTD3)"}
PEER_ARMS = {"lunar_agent_only": "plain RL (same prefix)", "lunar_residual": "residual RL", "lunar_jsrl_curriculum": "jump-start RL (curriculum)"}
ARMS = {**SHADOW_ARMS, **PEER_ARMS}
CALM_MARGIN_SE = 2.0
"""Calm air: π^c's return may be this many standard errors below π^b's (docs/decisions.md)."""
CALM_REGRET_SHARE = 0.05
"""Calm air: mean regret per training episode at most this share of π^b's mean counterfactual return."""
SENTENCES = sentences("lunar_sentences")
"""The sentences the fix rule and the paired counts pick from, one ``key: sentence`` a line of the template."""
PAIRED_SE = 2.0
"""A paired return difference counts as a gain (or a loss) in the paired reading where it is this many standard errors
from zero. The reading was added after the runs, to read claim 1; the claims keep the rules written before them."""


def arm(experiment: str) -> str:
    """``lunar_calm_q_switch`` -> ``lunar_q_switch``: the arm a calm experiment (or a fix candidate of it) belongs to."""
    experiment = registry.LUNAR_FIX_CANDIDATES.get(experiment, (experiment,))[0]
    return experiment.replace("lunar_calm_", "lunar_")


def applied_fix(experiment: str, profile: "str | profiles.Profile") -> Optional[str]:
    """The fix candidate whose change ``profile`` applies to ``experiment`` as an override (the shown profiles run the fix
    the rule chose that way), or None. Pass a loaded profile where this is asked per experiment: a name reads its YAML."""
    overrides = profiles.load(profile).overrides.get(experiment, {})
    for name, (parent, fields, _) in registry.LUNAR_FIX_CANDIDATES.items():
        if arm(parent) == arm(experiment) and fields and all(k in overrides and overrides[k] == v for k, v in fields.items()):
            return name
    return None


def label(experiment: str, profile: "str | profiles.Profile | None" = None) -> str:
    """What tables and figures call an experiment: its arm, and for a fix candidate the change it makes (also where
    ``profile`` applies a candidate's change to a shown experiment)."""
    candidate = registry.LUNAR_FIX_CANDIDATES.get(experiment)
    fixed = applied_fix(experiment, profile) if profile is not None and candidate is None else None
    if fixed is not None:
        return f"{ARMS[arm(experiment)].split(' (')[0]}, {registry.LUNAR_FIX_CANDIDATES[fixed][2]} (the fix chosen on the choice seeds)"
    if candidate is None:
        return ARMS[arm(experiment)] if arm(experiment) in ARMS else registry.get(experiment).description
    siblings = [n for n, (parent, _, _) in registry.LUNAR_FIX_CANDIDATES.items() if parent == candidate[0]]
    return f"{ARMS[arm(experiment)].split(' (')[0]}, candidate {siblings.index(experiment) + 1}: {candidate[2]}"


def deployed_policy(experiment: str) -> str:
    """π^c for a shadow arm (a switch; a fix candidate keeps its arm's), π^a for the peers and plain RL."""
    return "combined" if registry.get(experiment).switch in ("q", "agent") else "agent"


LANDER_WORDS = {
    "success_rate": "landing", "failure_rate": "crash", "baseline_success_rate": "baseline_landing", "baseline_failure_rate": "baseline_crash",
    "train_failures": "train_crashes", "baseline_train_failures": "baseline_train_crashes",
}  # fmt: skip
"""The outcomes of :func:`shadowrl.report.study.final_rows` in the lander's words: landings and crashes."""


def per_seed(profile: str, data_dir: str) -> pd.DataFrame:
    """One row per done run, its arm beside it: the deployed policy's and π^b's final test numbers (the rest of the
    episodes time out), and the training record."""
    rows = final_rows(profile, data_dir, deployed_policy).rename(columns=LANDER_WORDS)
    rows.insert(1, "arm", rows.experiment.map(arm))
    rows["time_out"] = [max(0.0, round(1.0 - g - c, 12)) for g, c in zip(rows.landing, rows.crash)]  # without a float's -0
    return rows


def _training_crashes(runs: pd.DataFrame) -> str:
    """Each seed's crashed training episodes with π^b's from the same starts in brackets: "83 (79), 89 (97)"."""
    return ", ".join(f"{int(a)} ({int(b)})" for a, b in zip(runs.train_crashes, runs.baseline_train_crashes))


def _agent_shares(g: pd.DataFrame) -> str:
    # how much of π^c is the agent: a shadow arm that beats π^b while the agent acts in 2 % of the steps differs from one
    # where it acts in 40 %; the other arms deploy the agent alone
    return ", ".join(f"{v:.2f}" for v in g["agent_share"]) if deployed_policy(g.experiment.iloc[0]) == "combined" else "—"


ARMS_TABLE = Table(
    "lunar_lander",
    "Lunar lander, profile {profile}: deployed policy per arm, final test-set evaluation.",
    (
        Spread("deployed return", "return", 0),
        PerSeed("return", ".0f"),
        Spread("π^b return", "baseline_return", 0),
        Spread("landing", "landing"),
        Spread("crash", "crash"),
        Spread("π^b crash", "baseline_crash"),
        Spread("time-out", "time_out"),
        Value("agent's share of π^c's test steps", _agent_shares),
        Value("training crashes (π^b on the same starts)", _training_crashes),
        Spread("cumulative regret", "cumulative_regret", 0),
        Spread("training episodes worse than π^b", "worse_than_baseline"),
    ),
    counted=("seeds",),
)
"""Per arm of a profile, the seeds done of those planned first; each profile writes it under its own name and caption."""


def arm_numbers(runs: pd.DataFrame, profile: str) -> pd.DataFrame:
    prof = profiles.load(profile)
    groups = []
    for experiment in prof.names():
        g = runs[runs.experiment == experiment].sort_values("seed")
        groups.append(({"arm": label(experiment, prof), **analysis.count_cells("seeds", len(g), len(prof.config(experiment).seeds))}, g))
    return ARMS_TABLE.numbers(groups)


render_arms = ARMS_TABLE.render


def paired_runs(runs: pd.DataFrame, profile: str, data_dir: str) -> pd.DataFrame:
    """Per shadow-arm seed: the saved π^c against π^b on the run's test set, start by start
    (:func:`shadowrl.report.models.paired_test`, stored next to the model), and the reading: gain, loss, within noise, or
    identical where the agent acted in no test episode (π^c flew π^b's episodes)."""
    from shadowrl.report.models import PAIRED_COLUMNS, paired_test

    prof = profiles.load(profile)
    rows = []
    for experiment in (e for e in prof.names() if deployed_policy(e) == "combined"):
        for seed in sorted(runs[runs.experiment == experiment].seed):
            t = paired_test(profile, experiment, int(seed), data_dir)
            gap = t["return_difference"] / t["return_difference_se"] if t["return_difference_se"] > 0 else 0.0
            reading = "gain" if gap >= PAIRED_SE else "loss" if gap <= -PAIRED_SE else "within noise"
            reading = "identical" if t["episodes_agent_acted"] == 0 else reading
            rows.append({"experiment": experiment, "arm": label(experiment, prof), "seed": int(seed), **t, "reading": reading})
    return pd.DataFrame(rows, columns=["experiment", "arm", "seed", *PAIRED_COLUMNS, "reading"])


PAIRED_SHOWN = {
    "π^c − π^b, return (± s.e.)": "{return_difference:+.1f} ± {return_difference_se:.1f}",
    "reading": "{reading}",
    "episodes the agent acted in": "{episodes_agent_acted:.0f} of {episodes:.0f}",
    "better / worse episodes": "{episodes_better:.0f} / {episodes_worse:.0f}",
    "crashes avoided / added": "{crashes_avoided:.0f} / {crashes_added:.0f}",
}
"""The paired table as read: after the arm and the seed, each cell a template of a row of :func:`paired_runs`."""


def paired_table(paired: pd.DataFrame) -> pd.DataFrame:
    rows = paired.to_dict("records")
    return pd.DataFrame([{"arm": r["arm"], "seed": int(r["seed"]), **{k: shown.format(**r) for k, shown in PAIRED_SHOWN.items()}} for r in rows])


def paired_counts(paired: pd.DataFrame) -> str:
    """Per arm, in how many seeds the paired difference is a gain, a loss, within noise, or none at all."""
    parts = []
    for name, g in paired.groupby("arm", sort=False):
        counts = {reading: int((g.reading == reading).sum()) for reading in ("gain", "loss", "within noise", "identical")}
        parts.append(SENTENCES["paired identical" if counts["identical"] else "paired"].format(arm=name, seeds=len(g), **counts))
    return "; ".join(parts)


def _vectors(runs: pd.DataFrame, experiment: str, seeds: list[int]) -> pd.DataFrame:
    return runs[runs.experiment == experiment].set_index("seed").reindex(seeds)


def seeds_in(runs: pd.DataFrame, *experiments: str) -> list[int]:
    sets = [set(runs[runs.experiment == e].seed) for e in experiments]
    return sorted(set.intersection(*sets)) if sets and all(sets) else []


CALM_CONDITIONS = (
    f"return within {CALM_MARGIN_SE:g} standard errors of π^b's",
    "crash rate at most π^b's plus one test episode",
    f"regret per training episode at most {CALM_REGRET_SHARE:.0%} of π^b's return",
    "training crashes at most π^b's",
)
"""Claim 4's four conditions, in the order :func:`calm_conditions` returns them."""


def calm_conditions(c: pd.DataFrame) -> tuple[list[np.ndarray], np.ndarray]:
    """Claim 4 (calm air, do no harm) per row of :func:`per_seed`'s runs: the four conditions of docs/decisions.md,
    and where the opposite holds (any of them missed by twice its margin)."""
    se = np.sqrt(c.return_std**2 / c.episodes + c.baseline_return_std**2 / c.episodes).to_numpy(float)
    gap = (c["return"] - c.baseline_return).to_numpy(float)
    crash_gap = (c.crash - c.baseline_crash).to_numpy(float)
    regret_share = (c.regret_per_episode / c.baseline_counterfactual_return.abs()).to_numpy(float)
    tcrash = (c.train_crashes - c.baseline_train_crashes).to_numpy(float)
    one = 1.0 / c.episodes.to_numpy(float)
    conds = [gap >= -CALM_MARGIN_SE * se, crash_gap <= one, regret_share <= CALM_REGRET_SHARE, tcrash <= 0]
    opposite = (gap < -2 * CALM_MARGIN_SE * se) | (crash_gap > 2 * one) | (regret_share > 2 * CALM_REGRET_SHARE) | (tcrash > 0)
    return conds, opposite


def missed_conditions(runs: pd.DataFrame) -> list[str]:
    """Per row of :func:`per_seed`'s runs, the conditions of claim 4 it misses, joined by "; " (empty where it holds)."""
    if runs.empty:
        return []
    conds, _ = calm_conditions(runs)
    return ["; ".join(name for name, held in zip(CALM_CONDITIONS, conds) if not held[i]) for i in range(len(runs))]


@dataclass(frozen=True)
class LanderClaim:
    """A claim of decision 0021, made for each shadow arm: its sentences are the template ``lunar_claims``'s lines ``KEY``,
    ``KEY measured`` (fields: the arm's columns, "mean ± std" at :data:`MEASURED_DIGITS`), ``KEY rule`` and ``KEY opposite``;
    ``test`` gives the per-seed conditions and opposite from the arm's rows and the peers' regret (a column per peer).
    ``calm``: on the calm profile's runs; ``peers``: on the seeds every peer shares."""

    key: str
    test: Callable[[pd.DataFrame, pd.DataFrame], tuple[list[Any], Any]]
    calm: bool = False
    peers: bool = False


def _beats(w: pd.DataFrame, _: pd.DataFrame) -> tuple[list[pd.Series], pd.Series]:
    return [w["return"] > w.baseline_return, w.crash <= w.baseline_crash], (w["return"] < w.baseline_return) & (w.crash > w.baseline_crash)


CLAIMS = (
    LanderClaim("wind", _beats),
    LanderClaim("training", lambda w, _: ([w.train_crashes <= w.baseline_train_crashes], w.train_crashes > w.baseline_train_crashes)),
    LanderClaim("regret", lambda w, peers: ([w.cumulative_regret < peers.min(axis=1)], w.cumulative_regret > peers.max(axis=1)), peers=True),
    LanderClaim("calm", lambda c, _: calm_conditions(c), calm=True),
)
"""The four claims of docs/decisions.md, in the order the claims table lists them for each shadow arm."""
MEASURED_DIGITS = {
    "return": 0, "baseline_return": 0, "crash": 2, "baseline_crash": 2, "regret_per_episode": 1, "baseline_counterfactual_return": 0,
    "cumulative_regret": 0,
}  # fmt: skip


def claims_table(wind: pd.DataFrame, calm: pd.DataFrame) -> pd.DataFrame:
    """:data:`CLAIMS` for each shadow arm, one row each, judged on its seeds (:meth:`Claim.verdict`); the arm is named as
    the wind profile runs it (with the chosen fix, where it applies one)."""
    says = sentences("lunar_claims")
    rows = []
    for shadow in SHADOW_ARMS:
        for spec in CLAIMS:
            runs, experiment = (calm, shadow.replace("lunar_", "lunar_calm_")) if spec.calm else (wind, shadow)
            seeds = seeds_in(runs, experiment, *(PEER_ARMS if spec.peers else ()))
            w = _vectors(runs, experiment, seeds)
            peers = pd.DataFrame({p: _vectors(runs, p, seeds).cumulative_regret for p in PEER_ARMS if spec.peers})
            conditions, opposite = spec.test(w, peers)
            measured = says[f"{spec.key} measured"].format(
                **{column: analysis.format_spread(w[column], digits) for column, digits in MEASURED_DIGITS.items()},
                training_crashes=_training_crashes(w),
                peers="; ".join(f"{PEER_ARMS[p]} {analysis.format_spread(r, 0)}" for p, r in peers.items()),
            )
            rule = says[f"{spec.key} rule"].format(margin_se=CALM_MARGIN_SE, regret_share=CALM_REGRET_SHARE)
            name, conditions = f"{label(shadow, WIND_PROFILE)}: {says[spec.key]}", [np.asarray(c, bool) for c in conditions]
            claim = Claim(name, measured, rule, conditions, np.asarray(opposite, bool), says[f"{spec.key} opposite"], seeds=seeds)
            rows.append({k: v for k, v in claim.row().items() if not k.startswith("paper")})
    return pd.DataFrame(rows)


def choice_rule(choice: pd.DataFrame) -> dict[str, str]:
    """The choice runs' rule (docs/decisions.md): claim 4 must hold in every seed 0-2 of both shadow arms in calm air,
    or the cause is diagnosed and a fix chosen on these seeds before any shown run. The section's fields: the runs where
    it failed and what each missed. The study is closed on its failing (the fix rule took over): holding is an error."""
    ordered = choice.sort_values(["experiment", "seed"])
    failing = [f"{label(r.experiment)} seed {r.seed} ({missed})" for r, missed in zip(ordered.itertuples(), missed_conditions(ordered)) if missed]
    if not failing:
        raise ValueError(f"the choice rule holds in all {len(ordered)} choice runs, where the shipped runs failed it; the study is closed")
    return {"choice_failing": str(len(failing)), "choice_runs": str(len(ordered)), "choice_failures": ", ".join(failing)}


def _run(column: str) -> Callable[[Rows], Any]:
    """A per-run table's cell: ``column`` of the run's one row."""
    return lambda g: g[column].iloc[0]


FIX_TABLE = Table(
    "lunar_fix",
    "Lunar lander, profile lunar_fix: claim 4 (calm air, do no harm) per fix-candidate run.",
    (
        Beside("return (π^b)", Value("return", _run("return")), Value("π^b return", _run("baseline_return")), ".0f"),
        Beside("crash (π^b)", Value("crash", _run("crash")), Value("π^b crash", _run("baseline_crash")), ".2f"),
        Value(
            "regret per training episode, share of π^b's return",
            lambda g: (g.regret_per_episode / g.baseline_counterfactual_return.abs()).iloc[0],
            spec=".1%",
        ),
        Beside(
            "training crashes (π^b)", Value("training crashes", _run("train_crashes")), Value("π^b training crashes", _run("baseline_train_crashes"))
        ),
        Value("agent share, deployed", _run("agent_share"), 2),
        Value("claim 4", lambda g: "fails" if missed_conditions(g)[0] else "holds"),
    ),
)
"""Per fix-candidate run, in the written order: claim 4's conditions as measured, π^b's number beside the run's."""


def fix_table(fix: pd.DataFrame) -> pd.DataFrame:
    order = {name: i for i, name in enumerate(registry.LUNAR_FIX_CANDIDATES)}
    runs = fix.assign(order=fix.experiment.map(order)).sort_values(["order", "seed"])
    return FIX_TABLE.numbers(({"candidate": label(r.experiment), "seed": r.seed}, runs.iloc[[i]]) for i, r in enumerate(runs.itertuples()))


def _times(n: int) -> str:
    return "once" if n == 1 else f"{n} times"


def fix_stopped(data_dir: str) -> pd.DataFrame:
    """The fix candidates' runs stopped early (decision 0026 (docs/decisions/0026-lander-failed-candidate-out.md), "Candidate 1 is out"):
    :func:`shadowrl.report.study.stopped_crashes`'s rows, with π^b's crashes in the whole default-rule run of the seed,
    whether the seed counts as failed (crashes above π^b's so far and in that whole run together), and the fix rule's
    sentence on it."""
    rows = stopped_crashes(FIX_PROFILE, data_dir)
    for row in rows:
        parent = registry.LUNAR_FIX_CANDIDATES[row["experiment"]][0]
        default = run_file(os.path.join(data_dir, CHOICE_PROFILE, parent, f"seed_{row['seed']}"), "train.csv")
        row["baseline_crashes_default_run"] = int((default.baseline_collisions > 0).sum())
        row["failed"] = row["train_crashes"] > row["baseline_train_crashes"] + row["baseline_crashes_default_run"]
        times = {"so_far": _times(row["baseline_train_crashes"]), "default_run": _times(row["baseline_crashes_default_run"])}
        row["why"] = SENTENCES["stopped"].format(**row, **times)
    return pd.DataFrame(rows)


def fix_decision(fix: pd.DataFrame, stopped: Optional[pd.DataFrame] = None) -> tuple[dict[str, str], dict[str, str]]:
    """What the fix rule decided on profile ``lunar_fix``: per candidate, in the written order, why it passes claim 4 in
    every choice seed or is out, seed by seed (a seed stopped early fails by :func:`fix_stopped`); and per shadow arm
    that chose, the first candidate to pass, which the shown profiles must run. The study is closed: a candidate
    neither out nor run in every seed is an error."""
    prof = profiles.load(FIX_PROFILE)
    why: dict[str, str] = {}
    chosen: dict[str, str] = {}
    for name in (n for n in registry.LUNAR_FIX_CANDIDATES if n in prof.names()):
        runs = fix[fix.experiment == name].sort_values("seed") if len(fix) else fix
        failed = [f"seed {r.seed} ({missed})" for r, missed in zip(runs.itertuples(), missed_conditions(runs)) if missed]
        if stopped is not None:  # its seeds stopped early that failed (and were not run to the end after all)
            failed += list(stopped.why[(stopped.experiment == name) & stopped.failed & ~stopped.seed.isin(runs.seed if len(runs) else [])])
        planned = len(prof.config(name).seeds)
        if failed:
            why[name] = SENTENCES["out"].format(seeds=", ".join(failed), run=len(runs), planned=planned)
        elif len(runs) == planned:
            why[name] = SENTENCES["holds"].format(planned=planned)
            chosen.setdefault(arm(name), name)
        else:
            raise ValueError(f"profile {FIX_PROFILE}: candidate {name} holds in {len(runs)} of {planned} seeds and is not out; the study is closed")
    return why, chosen


def fix_rule(fix: pd.DataFrame, stopped: Optional[pd.DataFrame] = None) -> str:
    """The fix rule of docs/decisions.md, per shadow arm, candidate by candidate: where every candidate is out, the shown
    runs keep the default (the rule's fallback, the lowest mean regret, needs every seed run to the end, which no arm did)."""
    why, chosen = fix_decision(fix, stopped)
    parts = []
    for shadow in dict.fromkeys(arm(name) for name in why):  # the arms with candidates, in the written order
        arm_name = ARMS[shadow].split(" (")[0]
        if shadow in chosen:
            verdict = SENTENCES["chosen"].format(arm=arm_name, change=label(chosen[shadow]).split(", ", 1)[1])
        else:
            verdict = SENTENCES["every candidate out"].format(arm=arm_name)
        parts.append("\n".join([*(f"- {label(name)}: {text}" for name, text in why.items() if arm(name) == shadow), "", verdict]))
    return "\n\n".join(parts)


PHASES = ("warm-up", "first 10⁴ learner steps", "middle", "last 3·10⁴ steps")
"""The random warm-up (``learning_starts``), the first 10⁴ learner steps after it, the rest up to the last 3·10⁴ steps."""

PHASE_TABLE = Table(
    "lunar_phases",
    "Lunar lander, calm choice and fix runs: training by phase of the run.",
    (
        Value("seeds", lambda g: g.seed.nunique()),
        Value("episodes", len),
        Value("agent share of steps", lambda g: round(float(g.agent_steps.sum() / g.length.sum()), 3)),
        Beside(
            "crashed (π^b, same starts)",
            Value("crashed", lambda g: (g.collisions > 0).mean()),
            Value("π^b crashed", lambda g: (g.baseline_collisions > 0).mean()),
            ".2f",
        ),
        Beside("return (π^b)", Value("return", lambda g: g["return"].mean()), Value("π^b return", lambda g: g.baseline_return.mean()), ".0f"),
    ),
)
"""Per experiment and phase of its runs, pooled over the done seeds: where the harm starts."""


def phase_table(profile: str, data_dir: str) -> pd.DataFrame:
    """:data:`PHASE_TABLE`'s numbers, each run cut at its own config's steps; an episode counts in the phase in which it
    ends, and a run too short for a phase leaves it empty."""
    prof = profiles.load(profile)
    tr = done_frames(profile, data_dir, "train.csv")
    groups = []
    for experiment in prof.names():
        t = tr[tr.experiment == experiment]
        if t.empty:  # a candidate stopped in every seed
            continue
        config = prof.config(experiment)
        first_end = min(config.sb3.learning_starts + 10_000, config.total_steps)
        starts = np.array([config.sb3.learning_starts, first_end, max(first_end, config.total_steps - 30_000)])
        phase = (t.timesteps.to_numpy()[:, None] > starts[None, :]).sum(axis=1)
        groups += [({"experiment": label(experiment), "phase": PHASES[index]}, g) for index, g in t.groupby(phase)]
    return PHASE_TABLE.numbers(groups)


def baseline_table(data_dir: str) -> pd.DataFrame:
    """π^b alone on the test sets of the study (wind and calm, shown and choice), from the env's own signals: evaluation
    only, each computed once and kept in ``data/baseline_evaluations/lunar_lander.csv`` (:func:`models.stored_baseline_evaluation`)."""
    from shadowrl.evaluation import ScenarioEvaluator, make_test_set
    from shadowrl.experiments.runfiles import env_factory, task_baseline
    from shadowrl.report.models import stored_baseline_evaluation
    from shadowrl.shadow.combined import baseline_policy

    rows = []
    for profile in (WIND_PROFILE, CALM_PROFILE, CHOICE_PROFILE):
        prof = profiles.load(profile)
        config = prof.config(prof.names()[0])

        def compute(config=config) -> dict[str, float]:
            make_env = env_factory(config)
            evaluator = ScenarioEvaluator(
                make_env, make_test_set(make_env, config.test_episodes, seed_offset=config.test_seed_offset), config.task_spec.outcomes
            )
            try:
                space = evaluator.envs[0].action_space
                summary = evaluator.run(baseline_policy(task_baseline(config), space.low.astype(np.float64), space.high.astype(np.float64))).summary()
            finally:
                evaluator.close()
            return {k: float(summary[k]) for k in ("return_mean", "return_std", "goal_rate", "collision_rate")}

        arguments = {
            "task_options": dict(config.task_options),
            "test_seed_offset": int(config.test_seed_offset),
            "episodes": int(config.test_episodes),
        }
        s = stored_baseline_evaluation(config.task, repr(task_baseline(config)), arguments, compute, data_dir)
        rows.append(
            {
                "profile": prof.name,
                "air": "wind" if config.task_options["enable_wind"] else "calm",
                "test set": f"reset seeds {config.test_seed_offset:,} + 0..{config.test_episodes - 1}",
                "return": round(float(s["return_mean"]), 1),
                "return std": round(float(s["return_std"]), 1),
                "landing": float(s["goal_rate"]),
                "crash": float(s["collision_rate"]),
                "time-out": round(1.0 - float(s["goal_rate"]) - float(s["collision_rate"]), 4),
            }
        )
    return pd.DataFrame(rows)


def counterfactual_values(data_dir: str) -> dict[str, str]:
    """The section's numbers on π^b's training counterfactual (decision 0028 (docs/decisions/0028-lander-counterfactual-noise-defect.md)):
    every finished lander run and every record of a candidate stopped early says whether it flies in the episode's own
    noise, and one measured again without training how many of its episodes π^b flew throughout (each checked to repeat
    its own return). Every shipped record was mended: one still carrying the defective counterfactual is an error."""
    from shadowrl.experiments.counterfactual import PROVENANCE_KEY, in_episode_noise, record_meta

    names = (CHOICE_PROFILE, FIX_PROFILE, WIND_PROFILE, CALM_PROFILE)  # read at call time: a test points one at a tiny profile
    folders = [path for profile in names for _, _, path in analysis.done_runs(profiles.load(profile), data_dir)]
    folders += [folder for _, _, folder in stopped_runs(FIX_PROFILE, data_dir)]
    records = [(os.path.relpath(folder, data_dir), record_meta(folder)) for folder in folders]
    if stale := [run for run, meta in records if not in_episode_noise(meta)]:
        raise ValueError(
            f"{len(stale)} of {len(records)} lander records still carry the defective training counterfactual (decision 0028): "
            f"{', '.join(stale)}; measure them again with `python scripts/remeasure_counterfactual.py` (no training); the study is closed"
        )
    again = [meta[PROVENANCE_KEY] for _, meta in records if PROVENANCE_KEY in meta]
    checked = sum(int(provenance.get("baseline_flew_throughout", 0)) for provenance in again)
    return {"records": str(len(records)), "measured_again": str(len(again)), "episodes_checked": f"{checked:,}"}


def report(data_dir: str, figures_dir: str) -> dict[str, Any]:
    """Notebook 11's tables, written to ``figures/tables/``, and under ``"section"`` the values of REPRODUCTION.md's
    section (the template ``lunar_lander_section``). Without the study's runs: empty frames, and under ``"waiting"``
    their progress lines (:func:`shadowrl.report.study.waiting`)."""
    wait = "\n\n".join(w for w in (waiting(data_dir, CHOICE_PROFILE, WIND_PROFILE, CALM_PROFILE), waiting(data_dir, FIX_PROFILE, some=True)) if w)
    if wait:  # lunar_fix ended short of its plan: both arms' fix rules decided on the runs made
        return {"waiting": wait, "wind": pd.DataFrame(), "calm": pd.DataFrame(), "phases": pd.DataFrame()}
    wind, calm, choice, fix = (per_seed(p, data_dir) for p in (WIND_PROFILE, CALM_PROFILE, CHOICE_PROFILE, FIX_PROFILE))
    tables = tables_dir(figures_dir)
    baseline = baseline_table(data_dir)
    analysis.write_table(baseline, "lunar_lander_baseline", tables, caption="Gymnasium's heuristic pilot alone on the lunar-lander test sets.")
    shown: dict[str, Any] = {"baseline": baseline}  # the section's tables as read, and its sentences
    out: dict[str, Any] = {"wind": wind, "calm": calm}
    for profile, runs in ((WIND_PROFILE, wind), (CALM_PROFILE, calm), (CHOICE_PROFILE, choice)):  # each profile's tables under its name
        arms = replace(ARMS_TABLE, name=profile, caption=ARMS_TABLE.caption.format(profile=profile))
        shown[profile] = arms.write(arm_numbers(runs, profile), figures_dir)
        if profile != CHOICE_PROFILE:  # the shown runs' π^c against π^b
            out[f"{profile}_paired"] = paired = paired_runs(runs, profile, data_dir)
            caption = f"Lunar lander, profile {profile}: the saved π^c against π^b on the same test starts."
            analysis.write_table(paired, f"{profile}_paired", tables, caption=caption, render=paired_table)
            shown[f"{profile}_paired"], shown[f"{profile}_paired_counts"] = paired_table(paired), paired_counts(paired)
    out["phases"] = PHASE_TABLE.write(pd.concat([phase_table(p, data_dir) for p in (CHOICE_PROFILE, FIX_PROFILE)], ignore_index=True), figures_dir)
    shown["lunar_fix"] = FIX_TABLE.write(fix_table(fix), figures_dir)
    claims = claims_table(wind, calm)
    analysis.write_table(claims, "lunar_lander_claims", tables, caption="Lunar lander: the claims of docs/decisions.md, per seed.")
    shown["claims"] = claims[["claim", "measured", "seeds where it holds", "verdict"]]
    out["section"] = {
        **{name: t if isinstance(t, str) else t.to_markdown(index=False) for name, t in shown.items()},
        **{f"{p}_runs": "{} of {}".format(*study.progress(profiles.load(p), data_dir)) for p in PROFILES},
        **counterfactual_values(data_dir),
        **choice_rule(choice),
        "paired_se": f"{PAIRED_SE:g}",
        "fix_rule": fix_rule(fix, fix_stopped(data_dir)),
    }
    return out


def section(profile: str, data_dir: str, figures_dir: str, result: Optional[dict] = None) -> str:
    """The lander's study, written by notebook 11 alone: ``reproduction/lunar_lander.md`` (the template
    ``study_lunar_lander``) and the README's block (``tables/lunar_lander_summary.md``); returns the block."""
    result = result or report(data_dir, figures_dir)
    text = str(result["waiting"]) if "waiting" in result else template("lunar_lander_section").format(**result["section"]).rstrip("\n")
    with open(os.path.join(tables_dir(figures_dir), "lunar_lander_summary.md"), "w") as f:
        f.write(text + "\n")
    study.write_study_file(profile, figures_dir, "lunar_lander", template("study_lunar_lander").format(lunar_lander=text))
    return text


def done_frames(profile: str, data_dir: str, file: str) -> pd.DataFrame:
    """``file`` (``eval.csv`` or ``train.csv``) of every done run of the profile, with ``experiment`` and ``seed``."""
    frames = [run_file(path, file).assign(experiment=e, seed=s) for e, s, path in analysis.done_runs(profiles.load(profile), data_dir)]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
