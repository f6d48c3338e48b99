"""Do no harm by design (issue 39): the candidate switches' choice runs, judged by the rule written before them.

Reads profile ``harm_choice`` (each candidate on the lunar lander in calm air and in wind, choice seeds 0-2) and the
records of its seeds stopped early (``data/harm_choice/stopped/<experiment>/seed_<n>/train.csv``). The rule is
decision 0031 (docs/decisions/0031-do-no-harm-by-design.md): per seed, no paired loss at 2 standard errors in either air, claim 4's
training tolerances in either air (regret per episode at most 5 % of π^b's counterfactual return, training crashes
no more than π^b's from the same starts), and in wind a paired gain in 2 of 3 seeds with a crash rate below π^b's in
3 of 3. A calm seed stopped early fails when its crashes so far exceed π^b's from the same starts so far.
"""

from __future__ import annotations

import pandas as pd

from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis
from shadowrl.report.lunar_lander import CALM_REGRET_SHARE, PAIRED_SE, paired_runs, per_seed
from shadowrl.report.spec import Study
from shadowrl.report.study import final_rows, has_failure_signal, mean_gap, stopped_crashes

PROFILE = "harm_choice"
GAIN_SEEDS = 2
"""Wind: seeds (of the 3 choice seeds) that must show a paired gain."""


def candidate(experiment: str) -> tuple[str, str]:
    """``lunar_calm_harm_lcb`` -> ``("lcb", "calm")``."""
    air = "calm" if experiment.startswith("lunar_calm_") else "wind"
    return experiment.split("harm_", 1)[1], air


def runs(data_dir: str) -> pd.DataFrame:
    """One row per done choice run: :func:`shadowrl.report.lunar_lander.per_seed` with its paired reading and the rule's
    per-seed conditions."""
    done = per_seed(PROFILE, data_dir)
    paired = paired_runs(done, PROFILE, data_dir)[["experiment", "seed", "return_difference", "return_difference_se", "reading"]]
    out = done.merge(paired, on=["experiment", "seed"], how="left")
    out["candidate"], out["air"] = zip(*out.experiment.map(candidate))
    regret_share = out.regret_per_episode / out.baseline_counterfactual_return.abs()
    out["no_paired_loss"] = out.reading != "loss"
    out["training_within_tolerance"] = (regret_share <= CALM_REGRET_SHARE) & (out.train_crashes <= out.baseline_train_crashes)
    out["gain"] = out.reading == "gain"
    out["fewer_crashes"] = out.crash < out.baseline_crash
    return out


def stopped(data_dir: str) -> pd.DataFrame:
    """The choice seeds stopped early, one row per record, and whether each fails the stopping rule."""
    rows = [{**r, **dict(zip(("candidate", "air"), candidate(r["experiment"])))} for r in stopped_crashes(PROFILE, data_dir)]
    frame = pd.DataFrame(rows, columns=["candidate", "air", "seed", "timesteps", "train_crashes", "baseline_train_crashes"])
    return frame.assign(failed=frame.train_crashes > frame.baseline_train_crashes)


def table(done: pd.DataFrame, halted: pd.DataFrame) -> pd.DataFrame:
    """Per candidate, air and seed: what the rule reads (numbers as numbers; the Markdown renders them)."""
    rows = []
    for r in done.itertuples():
        rows.append(
            {
                "candidate": r.candidate,
                "air": r.air,
                "seed": int(r.seed),
                "state": "done",
                "learner steps": int(r.timesteps),
                "π^c − π^b": r.return_difference,
                "± s.e.": r.return_difference_se,
                "paired reading": r.reading,
                "deployed crash rate": r.crash,
                "π^b crash rate": r.baseline_crash,
                "agent share": r.agent_share,
                "training crashes": int(r.train_crashes),
                "π^b's": int(r.baseline_train_crashes),
                "regret per episode, share of π^b's return": r.regret_per_episode / abs(r.baseline_counterfactual_return),
            }
        )
    for r in halted.itertuples():
        rows.append(
            {
                "candidate": r.candidate,
                "air": r.air,
                "seed": int(r.seed),
                "state": "stopped early" + (", failed" if r.failed else ""),
                "learner steps": int(r.timesteps),
                "training crashes": int(r.train_crashes),
                "π^b's": int(r.baseline_train_crashes),
            }
        )
    order = list(registry.DO_NO_HARM_CANDIDATES)
    return (
        pd.DataFrame(rows)
        .sort_values(["candidate", "air", "seed"], key=lambda c: c.map(order.index) if c.name == "candidate" else c)
        .reset_index(drop=True)
    )


def _harm_reason(run) -> str:
    """Which condition of the rule a finished choice run broke, first the deployed one."""
    if not run.no_paired_loss:
        return "a paired loss"
    if run.train_crashes > run.baseline_train_crashes:
        return f"{run.train_crashes} training crashes against π^b's {run.baseline_train_crashes}"
    return f"regret over {CALM_REGRET_SHARE:.0%} of π^b's return"


VERDICTS = ("out", "passed over", "passes", "safe without the gain")
"""What the rule says of a candidate: did harm; harmless in the runs made, passed over since the rule chose before its
other runs (the study is closed: profile ``harm_choice``); passes everything; did no harm in every choice run but
without the gain."""


def verdicts(done: pd.DataFrame, halted: pd.DataFrame) -> pd.DataFrame:
    """One row per candidate that ran, in the rule's order: its verdict (:data:`VERDICTS`), where it did harm, its runs, and
    its wind seeds with a paired gain and with fewer deployed crashes than π^b. Numbers stay numbers."""
    seeds = profiles.load(PROFILE).config(profiles.load(PROFILE).names()[0]).seeds
    rows = []
    for name in registry.DO_NO_HARM_CANDIDATES:
        failed_early = halted[(halted.candidate == name) & halted.failed]
        mine = done[done.candidate == name]
        if mine.empty and not (halted.candidate == name).any():  # never run (every shipped candidate ran)
            continue
        harm = mine[~(mine.no_paired_loss.astype(bool) & mine.training_within_tolerance.astype(bool))]
        where = [
            f"{r.air} seed {r.seed} (stopped early: {r.train_crashes} training crash{'' if r.train_crashes == 1 else 'es'} against π^b's {r.baseline_train_crashes})"
            for r in failed_early.itertuples()
        ] + [f"{r.air} seed {r.seed} ({_harm_reason(r)})" for r in harm.itertuples()]
        wind = mine[mine.air == "wind"]
        gains, fewer = int(wind.gain.sum()), int(wind.fewer_crashes.sum())
        complete = {(a, s) for a, s in zip(mine.air, mine.seed)} == {(a, s) for a in ("calm", "wind") for s in seeds}
        if where:
            verdict = "out"
        elif not complete:
            chosen = [r["candidate"] for r in rows if r["verdict"] in ("passes", "safe without the gain")]
            if not chosen:
                raise ValueError(f"{PROFILE} is closed: `{name}` misses runs, but the rule chose no candidate before it in its order")
            verdict = "passed over"
        else:
            verdict = "passes" if gains >= GAIN_SEEDS and fewer == len(wind) else "safe without the gain"
        rows.append(
            {
                "candidate": name,
                "verdict": verdict,
                "harm": ", ".join(where),
                "runs": len(mine),
                "planned": 2 * len(seeds),
                "wind seeds": len(wind),
                "wind seeds with a paired gain": gains,
                "wind seeds with fewer crashes": fewer,
            }
        )
    return pd.DataFrame(rows)


def status(done: pd.DataFrame, halted: pd.DataFrame) -> list[str]:
    """One line per candidate, in the rule's order: out (and why), chosen, safe but without the gain, or still open."""
    lines = []
    for r in verdicts(done, halted).to_dict("records"):
        name, gains, wind, fewer = r["candidate"], r["wind seeds with a paired gain"], r["wind seeds"], r["wind seeds with fewer crashes"]
        lines.append(
            {
                "out": f"`{name}`: out, it did harm in {r['harm']}.",
                "passed over": f"`{name}`: passed over, no harm in the {r['runs']} of its {r['planned']} choice runs made; the rule had chosen "
                f"before its other runs (wind: a paired gain in {gains} of {wind} seed{'' if wind == 1 else 's'}, crash rate below π^b's in {fewer}).",
                "passes": f"`{name}`: passes, no harm in {r['runs']} of {r['runs']} runs, a paired gain in wind in {gains} of {wind} seeds.",
                "safe without the gain": f"`{name}`: safe without the gain, no harm in {r['runs']} of {r['runs']} runs; wind: a paired gain in "
                f"{gains} of {wind} seeds, crash rate below π^b's in {fewer}.",
            }[r["verdict"]]
        )
    return lines


def outcome(table: pd.DataFrame, brief: bool = False) -> str:
    """What the rule picked, read in its order from :func:`verdicts`: the first candidate that passes, else the first safe
    one, the safe rule. ``brief``: the safe rule in one short sentence, for the README."""
    safe = table[table.verdict == "safe without the gain"]
    if (table.verdict == "passes").any() or safe.empty:  # the study is closed: its runs have neither
        raise ValueError(f"{PROFILE} is closed: in its runs no candidate passes the gain and one is safe; this table is not theirs")
    first = safe.iloc[0]
    if brief:
        return f"The safe rule, `{first.candidate}`, did no harm in {first.runs} of {first.runs} runs."
    return (
        f"No candidate passes the gain. The safe rule is `{first.candidate}`, the first in the rule's order that did no harm in all "
        f"{first.runs} choice runs, with a paired gain in {first['wind seeds with a paired gain']} of {first['wind seeds']} wind seeds."
    )


def fill(data_dir: str, figures_dir: str, **_: object) -> dict[str, str]:
    """The study's tables (``tables/do_no_harm``, ``harm_choice``, ``harm_verdicts``) and its template's values."""
    from shadowrl.report import earned
    from shadowrl.report.common import tables_dir

    today, prof = defaults_table(data_dir), profiles.load(PROFILE)
    caption = "Do no harm: today's shadow arms on every task (issue 39)."
    analysis.write_table(today, "do_no_harm", tables_dir(figures_dir), caption=caption, render=render_defaults)
    done, halted = runs(data_dir), stopped(data_dir)
    shown, judged = table(done, halted), verdicts(done, halted)
    analysis.write_table(shown, "harm_choice", tables_dir(figures_dir), caption="Do-no-harm candidates on the lander's choice seeds (issue 39).")
    analysis.write_table(judged, "harm_verdicts", tables_dir(figures_dir), caption="The do-no-harm rule's verdict on each candidate (issue 39).")
    rendered = shown.astype(object)
    for column in shown.select_dtypes("float").columns:  # a stopped seed has no deployed numbers
        rendered[column] = [f"{v:.2f}" if pd.notna(v) else "—" for v in shown[column]]
    return {
        "today": render_defaults(today).to_markdown(index=False),
        "profile": prof.name,
        "done": str(len(analysis.done_runs(prof, data_dir))),
        "planned": str(prof.planned_runs()),
        "stopped": str(len(halted)),
        "paired_se": f"{PAIRED_SE:g}",
        "lines": "\n".join(f"- {line}" for line in status(done, halted)) + f"\n\n**{outcome(judged)}**",
        "table": rendered.where(rendered.notna(), "—").to_markdown(index=False),
        "earned": earned.section(data_dir, figures_dir),
    }


STUDY = Study("study_do_no_harm", (PROFILE,), fill, partial=True, document="do_no_harm", after="lunar_lander",
              link="do no harm by design: the candidate switches")  # fmt: skip
"""The rule decided on the runs made, so the study reads ``harm_choice`` from its first run (``partial``)."""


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
"""Today's shadow arms on every task, where they ran on held-out seeds (the dense Q switch ran on seeds 0-4 only)."""


def render_defaults(numbers: pd.DataFrame) -> pd.DataFrame:
    """``do_no_harm`` as read: seed counts as "k of n", spreads as "mean ± std" (one seed: its value alone)."""
    shown = numbers.copy()
    n = numbers["seeds compared"]
    shown["π^c worse than π^b"] = [f"{k} of {m} ({how})" for k, m, how in zip(numbers["π^c worse than π^b"], n, numbers["compared by"])]
    shown["π^c better"] = [f"{k} of {m}" for k, m in zip(numbers["π^c better"], n)]
    spreads = {"training episodes worse than π^b": 2, "regret per training episode": 1, "agent share, deployed": 2}
    return analysis.render_spreads(shown.drop(columns=["seeds compared", "compared by"]), spreads)


def defaults_table(data_dir: str) -> pd.DataFrame:
    """One row per task and arm of today's defaults: seeds where π^c is worse or better than π^b, and the training
    record against π^b from the same starts. The lander reads its stored paired tests; the other tasks, which store no
    per-episode outcomes, compare the final evaluations' means at 2 standard errors (claim 4's deployed test)."""
    rows = []
    paired_by_profile: dict[str, pd.DataFrame] = {}  # one paired reading per lander profile, for both of its arms
    for task, label, profile, experiment in TODAYS_DEFAULTS:
        g = final_rows(profile, data_dir, lambda _: "combined", [experiment])
        if g.empty:
            continue
        if profile.startswith("lunar"):
            if profile not in paired_by_profile:
                paired_by_profile[profile] = paired_runs(per_seed(profile, data_dir), profile, data_dir)
            paired = paired_by_profile[profile][paired_by_profile[profile].experiment == experiment]
            worse, better, how = int((paired.reading == "loss").sum()), int((paired.reading == "gain").sum()), "paired"
        else:
            gap, se = mean_gap(g)
            worse, better, how = int((gap < -PAIRED_SE * se).sum()), int((gap > PAIRED_SE * se).sum()), "means"
        failures = (
            "—"
            if g.baseline_train_failures.isna().any() or not has_failure_signal(profile, experiment)
            else ", ".join(f"{int(a)} ({int(b)})" for a, b in zip(g.train_failures, g.baseline_train_failures))
        )
        rows.append(
            {
                "task": task,
                "arm": label,
                "seeds": f"{profiles.load(profile).name} {', '.join(str(s) for s in g.seed)}",
                "π^c worse than π^b": worse,
                "π^c better": better,
                "seeds compared": len(g),
                "compared by": how,
                **analysis.spread_cells("training episodes worse than π^b", g.worse_than_baseline),
                **analysis.spread_cells("regret per training episode", g.regret_per_episode),
                "training episodes with a failure (π^b's from the same starts)": failures,
                **analysis.spread_cells("agent share, deployed", g.agent_share),
            }
        )
    return pd.DataFrame(rows)
