"""Do no harm by design (issue 39): the candidate switches' choice runs, judged by the rule written before them.

Reads profile ``harm_choice`` (each candidate on the lunar lander in calm air and in wind, choice seeds 0-2) and the
records of its seeds stopped early (``data/harm_choice/stopped/<experiment>/seed_<n>/train.csv``). The rule is
decision 0031 (docs/decisions/0031-do-no-harm-by-design.md): per seed, no paired loss at 2 standard errors in either air, claim 4's
training tolerances in either air (regret per episode at most 5 % of π^b's counterfactual return, training crashes
no more than π^b's from the same starts), and in wind a paired gain in 2 of 3 seeds with a crash rate below π^b's in
3 of 3. A calm seed stopped early fails when its crashes so far exceed π^b's from the same starts so far. The study is
closed (its profile says why): a state its rule could reach only with other runs is an error.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.lunar_lander import CALM_REGRET_SHARE, PAIRED_SE, paired_runs, per_seed
from shadowrl.report.paths import sentences
from shadowrl.report.spec import Spread, Study, Table, Value
from shadowrl.report.study import final_rows, has_failure_signal, mean_gap, stopped_crashes

PROFILE = "harm_choice"
GAIN_SEEDS = 2
"""Wind: seeds (of the 3 choice seeds) that must show a paired gain."""


def candidate(experiment: str) -> tuple[str, str]:
    """``lunar_calm_harm_lcb`` -> ``("lcb", "calm")``."""
    return experiment.split("harm_", 1)[1], "calm" if experiment.startswith("lunar_calm_") else "wind"


def runs(data_dir: str) -> pd.DataFrame:
    """One row per done choice run: the lander's per-seed row with its paired reading and the rule's conditions."""
    done = per_seed(PROFILE, data_dir)
    paired = paired_runs(done, PROFILE, data_dir)[["experiment", "seed", "return_difference", "return_difference_se", "reading"]]
    out = done.merge(paired, on=["experiment", "seed"], how="left")
    out["candidate"], out["air"] = zip(*out.experiment.map(candidate))
    out["regret_share"] = out.regret_per_episode / out.baseline_counterfactual_return.abs()
    out["no_paired_loss"] = out.reading != "loss"
    out["training_within_tolerance"] = (out.regret_share <= CALM_REGRET_SHARE) & (out.train_crashes <= out.baseline_train_crashes)
    out["gain"] = out.reading == "gain"
    out["fewer_crashes"] = out.crash < out.baseline_crash
    return out


def stopped(data_dir: str) -> pd.DataFrame:
    """The choice seeds stopped early, one row per record, and whether each fails the stopping rule."""
    rows = [{**r, **dict(zip(("candidate", "air"), candidate(r["experiment"])))} for r in stopped_crashes(PROFILE, data_dir)]
    frame = pd.DataFrame(rows, columns=["candidate", "air", "seed", "timesteps", "train_crashes", "baseline_train_crashes"])
    return frame.assign(failed=frame.train_crashes > frame.baseline_train_crashes)


CHOICE_COLUMNS = {
    "timesteps": "learner steps",
    "return_difference": "π^c − π^b",
    "return_difference_se": "± s.e.",
    "reading": "paired reading",
    "crash": "deployed crash rate",
    "baseline_crash": "π^b crash rate",
    "agent_share": "agent share",
    "train_crashes": "training crashes",
    "baseline_train_crashes": "π^b's",
    "regret_share": "regret per episode, share of π^b's return",
}
"""The choice runs' table (``harm_choice``), one row per run: each column of :func:`runs` it shows, and its name there.
A seed stopped early has only its steps and training crashes."""


def table(done: pd.DataFrame, halted: pd.DataFrame) -> pd.DataFrame:
    """Per candidate (in the rule's order), air and seed: what the rule reads, numbers as numbers."""
    states = ["stopped early" + (", failed" if failed else "") for failed in halted.failed]
    rows = pd.concat([done.assign(state="done"), halted.assign(state=states)], ignore_index=True)
    shown = rows[["candidate", "air", "seed", "state", *CHOICE_COLUMNS]].rename(columns=CHOICE_COLUMNS)
    shown = shown.astype({column: int for column in ("seed", "learner steps", "training crashes", "π^b's")})
    order = list(registry.DO_NO_HARM_CANDIDATES)
    return shown.sort_values(["candidate", "air", "seed"], key=lambda c: c.map(order.index) if c.name == "candidate" else c).reset_index(drop=True)


def verdicts(done: pd.DataFrame, halted: pd.DataFrame) -> pd.DataFrame:
    """One row per candidate that ran, in the rule's order: its verdict ("out": it did harm; "passed over": harmless in the
    runs made, the rule having chosen before its other runs; "safe without the gain"), where it did harm, its runs, and
    its wind seeds with a paired gain and with fewer deployed crashes than π^b. In the closed study's runs no candidate
    passes, the one passed over comes after a safe one, and a finished run did harm by its training crashes only (no
    paired loss, no regret over the tolerance): any other state is an error."""
    prof = profiles.load(PROFILE)
    seeds = prof.config(prof.names()[0]).seeds
    rows = []
    for name in [c for c in registry.DO_NO_HARM_CANDIDATES if c in {*done.candidate, *halted.candidate}]:
        mine = done[done.candidate == name]
        harm = mine[~(mine.no_paired_loss & mine.training_within_tolerance)]
        if not (harm.no_paired_loss & (harm.train_crashes > harm.baseline_train_crashes)).all():
            raise ValueError(
                f"{PROFILE} is closed: its finished runs did harm by training crashes only, yet `{name}` did otherwise; these are not its runs"
            )
        where = [
            f"{r.air} seed {r.seed} (stopped early: {r.train_crashes} training crash{'' if r.train_crashes == 1 else 'es'} against π^b's {r.baseline_train_crashes})"
            for r in halted[(halted.candidate == name) & halted.failed].itertuples()
        ] + [f"{r.air} seed {r.seed} ({r.train_crashes} training crashes against π^b's {r.baseline_train_crashes})" for r in harm.itertuples()]
        wind = mine[mine.air == "wind"]
        gains, fewer = int(wind.gain.sum()), int(wind.fewer_crashes.sum())
        if where:
            verdict = "out"
        elif set(zip(mine.air, mine.seed)) != {(a, s) for a in ("calm", "wind") for s in seeds}:
            if not any(r["verdict"] == "safe without the gain" for r in rows):
                raise ValueError(f"{PROFILE} is closed: `{name}` misses runs, but the rule chose no candidate before it in its order")
            verdict = "passed over"
        elif gains >= GAIN_SEEDS and fewer == len(wind):
            raise ValueError(f"{PROFILE} is closed: in its runs no candidate passes, yet `{name}` does; these are not its runs")
        else:
            verdict = "safe without the gain"
        counts = {"runs": len(mine), "planned": 2 * len(seeds), "wind seeds": len(wind), "wind seeds with a paired gain": gains}
        rows.append({"candidate": name, "verdict": verdict, "harm": ", ".join(where), **counts, "wind seeds with fewer crashes": fewer})
    return pd.DataFrame(rows)


def status(done: pd.DataFrame, halted: pd.DataFrame) -> list[str]:
    """One line per candidate, in the rule's order: its verdict's line of ``templates/harm_status.md``, whose fields are
    :func:`verdicts`' columns."""
    return [
        sentences("harm_status")[r["verdict"]].format(**r, s="" if r["wind seeds"] == 1 else "s") for r in verdicts(done, halted).to_dict("records")
    ]


def outcome(table: pd.DataFrame) -> str:
    """What the rule picked, read in its order from :func:`verdicts`: the first safe candidate (none passes)."""
    safe = table[table.verdict == "safe without the gain"]
    if safe.empty:
        raise ValueError(f"{PROFILE} is closed: in its runs no candidate passes the gain and one is safe; this table is not theirs")
    return sentences("harm_status")["outcome"].format(**safe.iloc[0])


def fill(data_dir: str, figures_dir: str, **_: object) -> dict[str, str]:
    """The study's tables (``tables/do_no_harm``, ``harm_choice``, ``harm_verdicts``) and its template's values."""
    from shadowrl.report import earned

    prof = profiles.load(PROFILE)
    today = TODAY.write(defaults_table(data_dir), figures_dir)
    done, halted = runs(data_dir), stopped(data_dir)
    shown, judged = table(done, halted), verdicts(done, halted)
    analysis.write_table(shown, "harm_choice", tables_dir(figures_dir), caption="Do-no-harm candidates on the lander's choice seeds (issue 39).")
    analysis.write_table(judged, "harm_verdicts", tables_dir(figures_dir), caption="The do-no-harm rule's verdict on each candidate (issue 39).")
    floats = shown.select_dtypes("float").columns
    rendered = shown.astype(object).assign(**{c: shown[c].map("{:.2f}".format) for c in floats})  # a stopped seed has no deployed numbers: "—"
    return {
        "today": today.to_markdown(index=False),
        "profile": prof.name,
        "done": str(len(done)),
        "planned": str(prof.planned_runs()),
        "stopped": str(len(halted)),
        "paired_se": f"{PAIRED_SE:g}",
        "lines": "\n".join(f"- {line}" for line in status(done, halted)) + f"\n\n**{outcome(judged)}**",
        "table": rendered.where(shown.notna(), "—").to_markdown(index=False),
        "earned": earned.section(data_dir, figures_dir),
    }


STUDY = Study("study_do_no_harm", (PROFILE,), fill, document="do_no_harm", after="lunar_lander", link="do no harm by design: the candidate switches")

TODAYS_DEFAULTS = (
    ("reach-avoid, sparse ε=0.02", "Q switch, default rule", "q_heldout", "q_switch_sparse_eps002"),
    (
        "reach-avoid, sparse ε=0.02",
        "agent decision, default form, at λ = 2",
        "ad_confirm",
        "agent_decision_sparse_eps002_lam2-twin_min_invert_linear",
    ),
    ("reach-avoid, dense ε=0.2", "Q switch, default rule", "peers", "q_switch_dense_eps02"),
    ("reach-avoid, dense ε=0.2", "agent decision, default form", "ad_confirm", "agent_decision_dense_eps02-twin_min_invert_linear"),
    ("Pendulum + PD", "Q switch, default rule", "own_system", "pendulum_q_switch"),
    ("Pendulum + PD", "agent decision, default form", "own_system", "pendulum_agent_decision_ddpg_twin"),
    ("Mountain Car + energy pumping", "Q switch, default rule", "mountain_car", "mountain_car_q_switch"),
    ("Mountain Car + energy pumping", "agent decision, default form", "mountain_car", "mountain_car_agent_decision"),
    ("lunar lander, calm air", "Q switch with a margin (TD3)", "lunar_lander_calm", "lunar_calm_q_switch"),
    ("lunar lander, calm air", "agent decision (AgentDecisionTD3)", "lunar_lander_calm", "lunar_calm_agent_decision"),
    ("lunar lander, wind", "Q switch with a margin (TD3)", "lunar_lander", "lunar_q_switch"),
    ("lunar lander, wind", "agent decision (AgentDecisionTD3)", "lunar_lander", "lunar_agent_decision"),
)
"""Today's shadow arms on every task (task, arm, profile, experiment), where they ran on held-out seeds (the dense Q
switch ran on seeds 0-4 only)."""


TODAY = Table(
    "do_no_harm",
    "Do no harm: today's shadow arms on every task (issue 39).",
    (
        Value(
            "π^c worse than π^b",
            lambda g: int((g.reading == "loss").sum()),
            shown=lambda r: f"{analysis.count_text(r['π^c worse than π^b'], r['seeds compared'])} ({r['compared by']})",
        ),
        Value("π^c better", lambda g: int((g.reading == "gain").sum()), shown=lambda r: analysis.count_text(r["π^c better"], r["seeds compared"])),
        Value("seeds compared", len),
        Value("compared by", lambda g: g["compared by"].iloc[0]),
        Spread("training episodes worse than π^b", "worse_than_baseline"),
        Spread("regret per training episode", "regret_per_episode", 1),
        Value(
            "training episodes with a failure (π^b's from the same starts)",
            lambda g: (
                "—"
                if g.baseline_train_failures.isna().any() or not g.failure_signal.iloc[0]
                else ", ".join(f"{int(a)} ({int(b)})" for a, b in zip(g.train_failures, g.baseline_train_failures))
            ),
        ),
        Spread("agent share, deployed", "agent_share"),
    ),
    hidden=("seeds compared", "compared by"),
)
"""Per task and arm of :data:`TODAYS_DEFAULTS`: seeds where π^c is worse or better than π^b ("k of n", the first with how
they were compared), and the training record against π^b from the same starts."""

render_defaults = TODAY.render
""":data:`TODAY` as read (the README's harm block reads the CSV back through it)."""


def defaults_table(data_dir: str) -> pd.DataFrame:
    """:data:`TODAY`'s numbers. The lander reads its stored paired tests; the other tasks, which store no per-episode
    outcomes, compare the final evaluations' means at 2 standard errors (claim 4's deployed test)."""
    lander = {profile for _, _, profile, _ in TODAYS_DEFAULTS if profile.startswith("lunar")}
    paired = {profile: paired_runs(per_seed(profile, data_dir), profile, data_dir) for profile in lander}  # one for both of its arms
    groups = []
    for task, label, profile, experiment in TODAYS_DEFAULTS:
        g = final_rows(profile, data_dir, lambda _: "combined", [experiment])
        if profile in paired:
            readings = paired[profile].loc[paired[profile].experiment == experiment, ["seed", "reading"]]
            g = g.merge(readings, on="seed", how="left").assign(**{"compared by": "paired"})
        else:
            gap, se = mean_gap(g)
            g = g.assign(
                reading=np.select([gap < -PAIRED_SE * se, gap > PAIRED_SE * se], ["loss", "gain"], "within noise"), **{"compared by": "means"}
            )
        seeds = f"{profiles.load(profile).name} {', '.join(str(s) for s in g.seed)}"
        groups.append(({"task": task, "arm": label, "seeds": seeds}, g.assign(failure_signal=has_failure_signal(profile, experiment))))
    return TODAY.numbers(groups)
