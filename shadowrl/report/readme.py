"""The findings-first numbers: the README's verdict, findings and claims, and REPRODUCTION.md's summary.

The README holds blocks between ``<!-- BEGIN generated: NAME -->`` and ``<!-- END generated: NAME -->``;
:func:`update` rewrites each block from the shipped tables in ``figures/tables/`` (the main job calls it last,
once every notebook has written its tables), and ``tests/test_regeneration.py`` checks that the committed README
equals what the tables give. Text outside the blocks is hand-written and carries no numbers.
"""

from __future__ import annotations

import os
import re

import pandas as pd

from shadowrl.report import analysis
from shadowrl.report.paths import REPO_ROOT as ROOT
from shadowrl.report.paths import template
from shadowrl.report.study import REPORT_BODY, STUDY_DIR, STUDY_HEADER, write_study_files

README = os.path.join(ROOT, "README.md")


def _read(tables_dir: str, name: str) -> pd.DataFrame:
    return pd.read_csv(os.path.join(tables_dir, f"{name}.csv"))


VERDICTS = ("reproduced", "partly", "not reproduced", "contradicted", "not testable at this budget")


def peers_block(tables_dir: str) -> str:
    """Which method wins on what, from the peers notebook's generated summary."""
    with open(os.path.join(tables_dir, "peers_summary.md")) as f:
        summary = f.read().strip()
    from shadowrl.report.comparison import HORIZON_FOLLOWUP_PROFILE

    with open(os.path.join(tables_dir, f"{HORIZON_FOLLOWUP_PROFILE}_summary.md")) as f:
        followup = f.read().strip()
    return (
        "Shadow mode against jump-start RL, residual RL and plain RL on the same task and budget "
        "(`notebooks/10_peers.ipynb`, table `figures/tables/peers.md`):\n\n"
        + summary
        + "\n\nFollow-up: the jump-start curriculum with a guide horizon of at most H = 10, the baseline's longest "
        "successful episode here, against the shipped H = 50 (rule written before its runs: decision 0015 (docs/decisions/0015-jump-start-rl.md), "
        f'"What H = 50 means on this task"; table `figures/tables/{HORIZON_FOLLOWUP_PROFILE}.md`):\n\n' + followup
    )


PAPER_STEPS = 800_000
"""The paper's budget per run (its figures' last evaluation is at 7.8·10⁵ steps)."""


def _spread(row: pd.Series, column: str, digits: int = 2) -> str:
    """A numeric table's "mean ± std" cell, as its Markdown shows it (:data:`shadowrl.report.analysis.STD`)."""
    return analysis.spread_text(row[column], row[column + analysis.STD], digits)


def _counts(column: pd.Series) -> dict[str, int]:
    words = column[column != "—"]
    return {v: int((words == v).sum()) for v in VERDICTS} | {"of": int(len(words))}


STUDY_CLAIM_TABLES = {
    "reproduction": "the claim-by-claim detail",
    "confirmation_ad_confirm_claims": "the agent-decision confirmation",
    "lunar_lander_claims": "the lander",
    "screening_ad_screen_claims": "the agent-decision screen",
    "more_claims": "the remaining claims",
}
"""The other tables that give verdicts on the paper's claims (table -> what it is), whose contradicted verdicts the
README's verdict line counts beside the claims table's own."""


def contradicted_elsewhere(tables_dir: str) -> dict[str, int]:
    """Per study claims table (:data:`STUDY_CLAIM_TABLES`), how many of its verdict cells read "contradicted"."""
    counts = {}
    for name, label in STUDY_CLAIM_TABLES.items():
        if not os.path.exists(os.path.join(tables_dir, f"{name}.csv")):  # a profile without that study (a smoke run)
            continue
        table = _read(tables_dir, name)
        columns = ["verdict"] if "verdict" in table.columns else [c for c in table.columns if c != "variant"]
        cells = table[columns].astype(str).to_numpy().ravel()
        counts[label] = int(sum(c.startswith("contradicted") for c in cells))
    return counts


def verdict_block(tables_dir: str, profile: str) -> str:
    """The README's one-line verdict: how many claims each reading reproduces, at which fraction of the paper's budget."""
    summary = _read(tables_dir, "reproduction_summary")
    total = _read(tables_dir, "compute").query("experiment == 'TOTAL'").iloc[0]
    literal, default = _counts(summary["verdict, the paper's reading"]), _counts(summary["verdict, the package's default"])
    held = literal["reproduced"] + literal["partly"] + default["reproduced"] + default["partly"]
    word = "Reproduced" if literal["reproduced"] == literal["of"] else "Partly reproduced" if held else "Not reproduced"
    fraction = PAPER_STEPS // int(total.steps_per_run)
    return (
        f"**{word}, at 1/{fraction} of the paper's budget.** Of the claims each can be judged on, the paper's literal reading "
        f"reproduces {literal['reproduced']} of {literal['of']} ({_rest(literal)}); the package's defaults {default['reproduced']} of "
        f"{default['of']} ({_rest(default)}){_elsewhere_text(contradicted_elsewhere(tables_dir))}. Profile `{profile}`: "
        f"{int(total.runs)} runs of {int(total.steps_per_run):,} steps."
    )


def _rest(counts: dict[str, int]) -> str:
    """ "k partly, k contradicted[, k not reproduced][, k not testable at this budget]": the verdicts besides "reproduced"
    (the last two only where they occur)."""
    shown = [v for v in ("partly", "contradicted") if v in counts] + [v for v in ("not reproduced", "not testable at this budget") if counts.get(v)]
    return ", ".join(f"{counts[v]} {v}" for v in shown)


def _elsewhere_text(counts: dict[str, int]) -> str:
    named = [f"{label} {n}" for label, n in counts.items() if n]
    return f"; contradicted elsewhere: {', '.join(named)}" if named else ""


def findings_block(tables_dir: str) -> str:
    """The findings, each with its number, read from the generated tables."""
    perf = _read(tables_dir, "final_performance").set_index(["experiment", "policy"])
    q, base = perf.loc[("q_switch_sparse_eps002", "combined")], perf.loc[("q_switch_sparse_eps002", "baseline")]
    plain = perf.loc[("q_switch_plain_sparse_eps002", "combined")]
    ad_paper = perf.loc[("agent_decision_sparse_eps002_lam2", "combined")]
    base_rate = f"{base['goal rate']:.2f}"
    peers = _read(tables_dir, "peers").set_index(["setting", "arm"])
    q_row = peers.loc[("sparse ε=0.02", "shadow mode, Q switch (default rule)")]
    q_seeds = analysis.count_text(q_row["seeds above π^b"], q_row["seeds above π^b" + analysis.OF])
    confirm = _read(tables_dir, "confirmation_ad_confirm")
    variant = _read(tables_dir, "library_defaults").set_index("switch").loc["agent", "variant"]
    ad = confirm[(confirm.variant == variant) & (confirm.experiment == "agent_decision_sparse_eps002_lam2")]
    a = ad.iloc[0] if len(ad) else None
    ad_text = (
        (
            f"agent decision's default form (`{variant}`) at λ = 2 {analysis.spread_text(a['π^c goal rate'], a['π^c goal rate' + analysis.STD])} "
            f"against {a['π^b goal rate']:.2f} ({analysis.count_text(a['seeds above π^b'], a['seeds above π^b' + analysis.OF])}; "
            "`ad_confirm`, sparse ε = 0.02); both on held-out seeds 5-9 and test set"
        )
        if len(ad)
        else "agent decision's default: no held-out runs yet"
    )
    calib = _read(tables_dir, "calibration_verdicts").set_index("experiment")
    agent_only = calib.loc["agent_only_dense_eps02", "verdict"] if "agent_only_dense_eps02" in calib.index else "not calibrated yet"
    findings = [
        f"**The paper's literal readings fail at our budget.** The plain Q rule's π^c reaches the goal in {_spread(plain, 'goal rate')} of test "
        f"episodes and the tanh agent decision's (λ = 2) in {_spread(ad_paper, 'goal rate')}, against π^b's {base_rate} "
        "(sparse reward, ε = 0.02; `reduced`, seeds 0-4).",
        f"**Two fixes make both switches beat π^b.** The Q switch valuing the combined policy, with twin critics, "
        f"reaches the goal in {q_heldout_text(tables_dir, q_seeds, q, base_rate)}; {ad_text}.",
        over_ninety_finding(tables_dir, q),
        agent_only_finding(tables_dir, perf, agent_only),
        lunar_finding(tables_dir),
    ]
    findings += [mountain_car_finding(tables_dir)] if os.path.exists(os.path.join(tables_dir, "do_no_harm.csv")) else []
    findings += [do_no_harm_finding(tables_dir)] if os.path.exists(os.path.join(tables_dir, "harm_verdicts.csv")) else []
    return "\n".join(f"{i}. {text}" for i, text in enumerate(findings, 1))


def over_ninety_finding(tables_dir: str, in_sample: pd.Series) -> str:
    """Finding 3, from the held-out models (the same source as finding 2): the agent's share at the default margin, and the
    margin that brings it under 10 % with its goal rate; the in-sample share where the held-out study is missing."""
    head = '**"Over 90 % baseline steps" needs a margin.**'
    path = os.path.join(tables_dir, "margin_tradeoff.csv")
    if not os.path.exists(path):
        return (
            f"{head} The default Q switch hands the agent {_spread(in_sample, 'agent share')} of π^c's test steps (`reduced`, seeds 0-4, in-sample)."
        )
    g = _read(tables_dir, "margin_tradeoff")
    zero, under = g.iloc[0], g[g.agent_share_mean < 0.1]
    text = (
        f"{head} At its default margin {zero.margin:g} the Q switch hands the agent {analysis.spread_text(zero.agent_share_mean, zero.agent_share_std)} "
        "of π^c's test steps (the paper: under 0.1)"
    )
    if under.empty:
        return f"{text}; no margin tried brings it under 0.1 (`q_heldout`, held-out seeds 5-9 and test set)."
    best = under.loc[under.goal_rate_mean.idxmax()]
    return (
        f"{text}; margin {best.margin:g}, set at evaluation on the same seeds, gives {best.agent_share_mean:.2f} at goal rate {best.goal_rate_mean:.2f} "
        f"(π^b: {best.baseline_goal_rate_mean:.2f}; `q_heldout`, as in 2)."
    )


def q_heldout_text(tables_dir: str, in_sample_seeds: str, in_sample: pd.Series, base_rate: str) -> str:
    """The default Q rule's headline number: held-out seeds 5-9 on the held-out test set (the saved models' evaluation),
    tagged with its experiment; the in-sample number where the held-out study is missing."""
    path = os.path.join(tables_dir, "heldout_q_switch.csv")
    held = _read(tables_dir, "heldout_q_switch") if os.path.exists(path) else pd.DataFrame()
    row = held[(held.seeds == "5-9") & held["test set"].str.startswith("held out")] if len(held) else held
    if not len(row):
        return (
            f"{_spread(in_sample, 'goal rate')} of test episodes against π^b's {base_rate} ({in_sample_seeds} seeds above π^b; seeds 0-4, in-sample)"
        )
    r = row.iloc[0]
    return (
        f"{analysis.spread_text(r['π^c goal rate'], r['π^c goal rate' + analysis.STD])} of test episodes against π^b's {r['π^b goal rate']:.2f} "
        f"({analysis.count_text(r['seeds above π^b'], r['seeds above π^b' + analysis.OF])} seeds above π^b; `q_heldout`)"
    )


def agent_only_finding(tables_dir: str, perf: pd.DataFrame, calibrated: str) -> str:
    """Where our agent alone stands against the paper's: at our budget, past it, and under the paper's DDPG reading."""
    ours = perf.loc[("agent_only_dense_eps02", "agent")]
    head = f"**DDPG's settings decide how fast our agent alone learns.** Dense ε = 0.2, goal rate at 10⁵ (seeds 0-4): {_spread(ours, 'goal rate')}"
    path = os.path.join(tables_dir, "paper_ddpg.csv")
    if not os.path.exists(path):
        return f"{head}; past 1.8·10⁵ steps {calibrated} ([calibration](reproduction/calibration.md))."
    ddpg = _read(tables_dir, "paper_ddpg").set_index(["experiment", "step"])
    at_budget, last = ddpg.loc[("agent_only_dense_eps02", 120_000)], ddpg.loc[("agent_only_dense_eps02", 300_000)]
    package, paper_reading = last["package's settings per seed"], last["paper's reading per seed"]
    early = at_budget["package's settings per seed"]
    verdicts = (
        _read(tables_dir, "paper_ddpg_verdicts").set_index("experiment")
        if os.path.exists(os.path.join(tables_dir, "paper_ddpg_verdicts.csv"))
        else None
    )
    q = ""
    if verdicts is not None and "q_switch_plain_sparse_eps002" in verdicts.index:
        v = verdicts.loc["q_switch_plain_sparse_eps002"]
        as_baseline = "" if v["seeds deploying π^b"] == "none" else v["seeds deploying π^b"]
        q = f". Under them the plain Q switch {v.verdict.split(':')[0]} ({v.seeds} of {v.planned}" + (
            f"; seed {as_baseline} deploying π^b)" if as_baseline else ")"
        )
    return (
        f"{head} (the paper: {at_budget['paper mean']:.2f} at 1.2·10⁵; seeds 5-7 there: {early}). At 3·10⁵: ours {package}; under SB3 2.2.1's "
        f"defaults (no π^b prefix) {paper_reading}; the paper {last['paper mean']:.2f}{q} ([calibration](reproduction/calibration.md))."
    )


def mountain_car_finding(tables_dir: str) -> str:
    """The further system's finding (issue 39), from the do-no-harm table: today's defaults where π^b is near-optimal
    and the reward comes late."""
    table = _read(tables_dir, "do_no_harm").set_index(["task", "arm"])
    row = table.loc[("Mountain Car + energy pumping", "Q switch, default rule")]
    return (
        "**The same holds on a system nobody here tuned for.** On Mountain Car with the energy-pumping controller, the "
        f"default Q switch's π^c is worse than π^b in {row['π^c worse than π^b']} of {row['seeds compared']} held-out seeds and better "
        f"in {row['π^c better']} of {row['seeds compared']} ([do_no_harm](reproduction/do_no_harm.md))."
    )


def do_no_harm_finding(tables_dir: str) -> str:
    """Issue 39's search for a switch that does no harm by design and still gains, from the rule's verdicts
    (``harm_verdicts``, :func:`shadowrl.report.do_no_harm.verdicts`)."""
    from shadowrl.report.do_no_harm import outcome

    table = _read(tables_dir, "harm_verdicts")
    harmless = table[table.verdict != "out"]
    if chosen := earned_chosen(tables_dir):
        return chosen
    return (
        f"**No switch yet does no harm and gains.** {int((table.verdict == 'out').sum())} of {len(table)} candidates did harm on the "
        f"lander; the other {len(harmless)} gained at 2 s.e. in "
        + ", ".join(f"{int(r['wind seeds with a paired gain'])} of {int(r['wind seeds'])} ({r.candidate})" for _, r in harmless.iterrows())
        + " wind seeds. "
        f"{outcome(table, brief=True)} ([do_no_harm](reproduction/do_no_harm.md))"
    )


def earned_chosen(tables_dir: str) -> str:
    """Finding 7's lead: the candidate issue 49's rule chose on the choice seeds, its wind gains, what it did in calm air
    and its wind training budget, from the choice table (``""`` without it: a smoke profile)."""
    from shadowrl.report import earned

    if not os.path.exists(os.path.join(tables_dir, "earned_choice.csv")):
        return ""
    rows = _read(tables_dir, "earned_choice")
    name = earned.choice(rows)
    mine = rows[rows.experiment.map(earned.candidate).eq(name)]
    wind, calm = (mine[mine.experiment.map(earned.air).eq(where)] for where in ("wind", "calm air"))
    acted = (
        "never acted"
        if calm["agent share (training)"].eq(0).all()
        else f"acted in {int(calm['agent share (training)'].gt(0).sum())} of {len(calm)} seeds"
    )
    label, what = earned.CANDIDATES[name].split(", ", 1)
    return (
        f"**Earned control gains in wind on its choice seeds, at a training cost.** {label} ({what}) gained in "
        f"{int(wind.deployed.eq('gain').sum())} of {len(wind)} wind seeds; in calm air it {acted}; its "
        f"wind training broke the return budget in {int((~wind['budget held']).sum())} of {len(wind)}. {earned_confirmed(tables_dir)}"
    )


def earned_confirmed(tables_dir: str) -> str:
    """Finding 7's close: the confirmation's runs so far, the lander in wind and the systems where π^c never acted, from
    the confirmation's table."""
    from shadowrl.experiments import profiles
    from shadowrl.report import earned_confirm
    from shadowrl.report.study import has_failure_signal

    prof = profiles.load(earned_confirm.PROFILE)
    planned = sum(len(prof.config(e).seeds) for e in earned_confirm.SYSTEMS)
    path = os.path.join(tables_dir, "earned_confirm.csv")
    table = _read(tables_dir, "earned_confirm").set_index("system") if os.path.exists(path) else pd.DataFrame()
    done = int(table["seeds done"].sum()) if len(table) else 0
    w = table.loc[earned_confirm.SYSTEMS[earned_confirm.WIND]]  # the wind runs are in
    n, goal = int(w["seeds done"]), f"{earned_confirm.WIND_GAINS} of {len(prof.config(earned_confirm.WIND).seeds)}"
    fewer = w["fewer deployed crashes"]  # "k of n", as the table shows it
    wind = f"wind gain {int(w['paired gain at 2 s.e.'])} of {n}, fewer crashes {fewer} (goal: {goal}, {n} of {n}), budget broken {n - int(w['budget held'])} of {n}"
    signal = {earned_confirm.SYSTEMS[e]: has_failure_signal(earned_confirm.PROFILE, e) for e in earned_confirm.SYSTEMS}
    silent = [s for s in table.index if not signal[s] and table.loc[s, "agent share in training (mean ± std)"] == 0] if len(table) else []
    systems = f"{len(silent)} system{'s' if len(silent) != 1 else ''}"
    never = f"; π^c never acted in the {systems} with no failure signal" if silent else ""
    return f"Held out ({done} of {planned} runs): {wind}{never} ([earned_confirm](reproduction/earned_confirm.md))."


HARM_TITLE = "Where π^b is already good, shadow mode can do harm"


def lunar_finding(tables_dir: str) -> str:
    """Finding 5: shadow mode where π^b is already good (the lunar lander in calm air), from its tables."""
    return f"**{HARM_TITLE}** {lunar_evidence(tables_dir)}"


def lunar_evidence(tables_dir: str) -> str:
    """The calm-air lander's numbers behind finding 5."""
    path = os.path.join(tables_dir, "lunar_lander_calm.csv")
    if not os.path.exists(path):
        return "(the lunar lander in calm air): no runs yet."
    calm = pd.read_csv(path).set_index("arm")
    paired = pd.read_csv(os.path.join(tables_dir, "lunar_lander_calm_paired.csv"))
    ad_arm = next(a for a in calm.index if a.startswith("agent decision"))
    q_arm = next(a for a in calm.index if a.startswith("Q switch"))
    ad_paired = paired[paired.arm == ad_arm]
    losses = int((ad_paired.reading == "loss").sum())
    crashes = calm.loc[ad_arm, "training crashes (π^b on the same starts)"]
    q_paired = paired[paired.arm == q_arm]
    return (
        f"(the lunar lander in calm air). Agent decision (`AgentDecisionTD3`, bounded decision) "
        f"deploys {calm.loc[ad_arm, 'deployed return']:.0f} against π^b's {calm.loc[ad_arm, 'π^b return']:.0f}, "
        f"a paired loss in {losses} of {len(ad_paired)} seeds, with training crashes {crashes} (π^b's, same starts, in brackets). "
        f"The Q switch with a margin does no harm by handing over almost nothing: the agent acted in at most "
        f"{int(q_paired.episodes_agent_acted.max())} of {int(q_paired.episodes.max())} test episodes per seed."
    )


def compact_markdown(table: pd.DataFrame) -> str:
    """A pipe table without the padding that aligns its columns in the source: the same table on GitHub, in fewer
    bytes (the README's first screen has a budget of 8,000)."""
    rows = [list(map(str, table.columns)), [":--"] * len(table.columns)] + [[str(v) for v in r] for r in table.itertuples(index=False)]
    return "\n".join("| " + " | ".join(r) + " |" for r in rows)


def claims_block(tables_dir: str) -> str:
    """The narrow claims table (:func:`shadowrl.report.document.narrow_claims`)."""
    from shadowrl.report.document import narrow_claims
    from shadowrl.report.reproduction import LITERAL_AGENT_ONLY, LITERAL_SHADOW, render_summary

    summary = _read(tables_dir, "reproduction_summary")
    cells = summary["ours, the paper's reading"].astype(str)
    agent_only, shadow = (int(cells.str.contains(marker, regex=False).sum()) for marker in (LITERAL_AGENT_ONLY, LITERAL_SHADOW))
    shadow_text = f", {shadow} with the prefix (0048)" if shadow else ""
    return (
        compact_markdown(narrow_claims(render_summary(summary)))
        + '\n\nOurs: the verdict and the seeds where the claim holds (the opposite in brackets), at 10⁵ steps; "—": no verdict. '
        f"Literal: {agent_only} of {len(summary)} claims on SB3 2.2.1's DDPG defaults (no π^b prefix; decision 0036){shadow_text}, "
        "the rest on ours. The numbers behind each cell: [REPRODUCTION.md](REPRODUCTION.md)."
    )


def blocks(tables_dir: str, profile: str) -> dict[str, str]:
    return {"verdict": verdict_block(tables_dir, profile), "findings": findings_block(tables_dir), "claims": claims_block(tables_dir)}


def render(text: str, generated: dict[str, str]) -> str:
    """``text`` with every generated block replaced; a block named in ``generated`` but absent is an error."""
    for name, body in generated.items():
        pattern = re.compile(rf"(<!-- BEGIN generated: {name} -->).*?(<!-- END generated: {name} -->)", re.S)
        if not pattern.search(text):
            raise ValueError(f"README has no generated block {name!r}")
        text = pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)
    return text


def update(tables_dir: str, profile: str, path: str = README) -> str:
    """Rewrite the README's generated blocks from ``tables_dir``; returns the new text."""
    with open(path) as f:
        text = render(f.read(), blocks(tables_dir, profile))
    with open(path, "w") as f:
        f.write(text)
    return text


USING = os.path.join(ROOT, "docs", "using.md")


def harm_block(tables_dir: str) -> str:
    """docs/using.md's "what is not guaranteed": the lander in calm air, per arm, from its tables."""
    path = os.path.join(tables_dir, "lunar_lander_calm.csv")
    if not os.path.exists(path):
        return "No calm-air lander run has landed yet."
    from shadowrl.report.lunar_lander import render_arms

    calm = render_arms(pd.read_csv(path))
    table = calm[["arm", "deployed return", "π^b return", "training crashes (π^b on the same starts)", "agent's share of π^c's test steps"]]
    text = (
        lunar_finding(tables_dir)
        + "\n\n"
        + table.to_markdown(index=False)
        + "\n\nPer seed; the detail, and the wind where π^b fails: [reproduction/lunar_lander.md](../reproduction/lunar_lander.md)."
    )
    every = os.path.join(tables_dir, "do_no_harm.csv")
    if os.path.exists(every):
        from shadowrl.report.do_no_harm import render_defaults

        today = render_defaults(pd.read_csv(every))[["task", "arm", "π^c worse than π^b", "π^c better", "regret per training episode"]]
        text += (
            "\n\n**Today's shadow arms, run without the gate** (each row's profile and seeds in do_no_harm.md below; π^c against π^b "
            "at 2 standard errors, paired on the lander; regret in return units, negative where the system earned more than π^b would have):\n\n"
            + today.to_markdown(index=False)
            + "\n\nWith training failures and the agent's share: [reproduction/do_no_harm.md](../reproduction/do_no_harm.md)."
        )
    return text


def update_using(tables_dir: str, path: str = USING) -> str:
    """Rewrite docs/using.md's generated block from ``tables_dir``; returns the new text."""
    with open(path) as f:
        text = render(f.read(), {"harm": harm_block(tables_dir)})
    with open(path, "w") as f:
        f.write(text)
    return text


SUMMARY_TEMPLATE = template("summary")


def _claims_with(summary: pd.DataFrame, column: str, verdicts: tuple[str, ...]) -> str:
    chosen = summary[summary[column].isin(verdicts)]
    return "; ".join(f"{c.rstrip('.')} ({v})" for c, v in zip(chosen.claim, chosen[column])) + "." if len(chosen) else "none."


def summary_block(tables_dir: str, profile: str) -> str:
    """REPRODUCTION.md's summary, in the shape of a replication report, from the generated tables."""
    summary = _read(tables_dir, "reproduction_summary")
    return SUMMARY_TEMPLATE.format(
        verdict=verdict_block(tables_dir, profile),
        claims=len(summary),
        reproduced=_claims_with(summary, "verdict, the package's default", ("reproduced",)),
        failed=_claims_with(summary, "verdict, the paper's reading", ("not reproduced", "contradicted")),
        findings=lunar_evidence(tables_dir),
        determinism=determinism_text(tables_dir),
    ).rstrip()


def determinism_text(tables_dir: str) -> str:
    """What retraining on another machine did (the previous-machines table): determinism holds on one machine only."""
    if not os.path.exists(os.path.join(tables_dir, "previous_machines.csv")):
        return "The same seed gives the same numbers on one machine; across machines, rounding can flip a near-tie."
    runs = _read(tables_dir, "previous_machines")
    flipped = runs[runs["above π^b before"] != runs["above π^b now"]]
    named = "; ".join(
        f"`{r.run}` from {r['π^c goal rate before']:.2f} to {r['π^c goal rate now']:.2f} against π^b's {r['π^b goal rate']:.2f}"
        for _, r in flipped.iterrows()
    )
    return (
        f"The same seed gives the same numbers on one machine only: of {len(runs)} shipped runs retrained on a fresh machine, "
        f"{int((~runs['eval.csv identical']).sum())} differ, and {len(flipped)} flipped a seed's verdict against π^b"
        + (f" ({named})" if named else "")
        + "; the code that made them, run again on the new machine, gave the new numbers to the last digit (`scripts/rerun_probe.py`, "
        "[decision 0012](docs/decisions/0012-confirming-the-chosen-variant.md)), so the machine made the difference."
    )


def fill_reproduction(tables_dir: str, profile: str, report: str) -> None:
    """The report's one writer, the main job's last step: REPRODUCTION.md from notebook 08's body
    (:data:`~shadowrl.report.study.REPORT_BODY`), its summary block and the peers study beside it
    (``reproduction/peers.md``) from every notebook's tables. A profile without the shipped tables (a smoke run) gets
    neither block; without the body (notebook 08 never ran), nothing is written."""
    body = os.path.join(tables_dir, REPORT_BODY)
    if not os.path.exists(body):
        return
    with open(body) as f:
        text = f.read()
    peers = os.path.join(tables_dir, "peers_summary.md")
    if os.path.exists(os.path.join(tables_dir, "reproduction_summary.csv")):
        text = render(text, {"summary": summary_block(tables_dir, profile)})
        if os.path.exists(peers):
            write_study_files(
                os.path.join(os.path.dirname(report), STUDY_DIR),
                {
                    "peers": "# Shadow mode and its peers\n\n"
                    + STUDY_HEADER.format(profile=profile)
                    + peers_block(tables_dir)
                    + "\n\n![Deployed goal rate against the regret while learning, one point per seed](../figures/peers_tradeoff.png)\n"
                    "![Regret over training, per seed](../figures/peers_regret.png)"
                },
            )
    with open(report, "w") as f:
        f.write(text)
