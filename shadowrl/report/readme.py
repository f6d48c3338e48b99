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

from shadowrl.experiments import profiles
from shadowrl.report import analysis, calibration, do_no_harm, earned, earned_confirm, lunar_lander
from shadowrl.report.comparison import HORIZON_FOLLOWUP_PROFILE
from shadowrl.report.document import narrow_claims
from shadowrl.report.paths import REPO_ROOT as ROOT
from shadowrl.report.paths import sentences, template
from shadowrl.report.reproduction import LITERAL_AGENT_ONLY, LITERAL_SHADOW, VERDICT_ORDER, render_summary
from shadowrl.report.study import REPORT_BODY, STUDY_DIR, STUDY_HEADER, has_failure_signal, write_study_files

README = os.path.join(ROOT, "README.md")
USING = os.path.join(ROOT, "docs", "using.md")


def _read(tables_dir: str, name: str) -> pd.DataFrame:
    return pd.read_csv(os.path.join(tables_dir, f"{name}.csv"))


def _filled(text: str, **fields: object) -> str:
    """A template (:func:`~shadowrl.report.paths.template`) filled in, without the newline its file ends with: the blocks
    are set into running text."""
    return text.format(**fields).rstrip("\n")


def peers_block(tables_dir: str) -> str:
    """Which method wins on what, from the peers notebook's generated summary and its horizon follow-up's."""
    with open(os.path.join(tables_dir, "peers_summary.md")) as f:
        summary = f.read().strip()
    with open(os.path.join(tables_dir, f"{HORIZON_FOLLOWUP_PROFILE}_summary.md")) as f:
        followup = f.read().strip()
    return _filled(template("peers_block"), summary=summary, followup=followup, followup_profile=HORIZON_FOLLOWUP_PROFILE)


PAPER_STEPS = 800_000
"""The paper's budget per run (its figures' last evaluation is at 7.8·10⁵ steps)."""


def _spread(row: pd.Series, column: str, digits: int = 2) -> str:
    """A numeric table's "mean ± std" cell, as its Markdown shows it (:data:`shadowrl.report.analysis.STD`)."""
    return analysis.spread_text(row[column], row[column + analysis.STD], digits)


def _count(row: pd.Series, column: str) -> str:
    """A numeric table's "k of n" cell, as its Markdown shows it (:data:`shadowrl.report.analysis.OF`)."""
    return analysis.count_text(row[column], row[column + analysis.OF])


def _counts(column: pd.Series) -> dict[str, int]:
    words = column[column != "—"]
    return {v: int((words == v).sum()) for v in VERDICT_ORDER} | {"of": int(len(words))}


STUDY_CLAIM_TABLES = {table: row.split(" | ") for table, row in sentences("other_studies").items()}
"""The other tables that give verdicts on the paper's claims (table -> the study as a link to its file, what it
judges), whose contradicted verdicts the README's verdict line counts beside the claims table's own."""


def study_verdicts(tables_dir: str) -> pd.DataFrame:
    """Per study claims table (:data:`STUDY_CLAIM_TABLES`): its verdict cells and how many read "contradicted"."""
    rows = []
    for name, (study, judges) in STUDY_CLAIM_TABLES.items():
        if not os.path.exists(os.path.join(tables_dir, f"{name}.csv")):  # a profile without that study (a smoke run)
            continue
        table = _read(tables_dir, name)
        columns = ["verdict"] if "verdict" in table.columns else [c for c in table.columns if c != "variant"]
        judged = [c for c in table[columns].astype(str).to_numpy().ravel() if c.startswith(VERDICT_ORDER)]
        rows.append((study, judges, len(judged), sum(c.startswith("contradicted") for c in judged)))
    return pd.DataFrame(rows, columns=["study", "what it judges", "verdicts", "contradicted"])


def _rest(counts: dict[str, int]) -> str:
    """ "k partly, k contradicted[, k not reproduced][, k not testable at this budget]": the verdicts besides "reproduced"
    (the last two only where they occur)."""
    shown = ["partly", "contradicted"] + [v for v in ("not reproduced", "not testable at this budget") if counts.get(v)]
    return ", ".join(f"{counts[v]} {v}" for v in shown)


def verdict_block(tables_dir: str, profile: str) -> str:
    """The README's one-line verdict: how many claims each reading reproduces, at which fraction of the paper's budget."""
    summary = _read(tables_dir, "reproduction_summary")
    total = _read(tables_dir, "compute").query("experiment == 'TOTAL'").iloc[0]
    literal, default = _counts(summary["verdict, the paper's reading"]), _counts(summary["verdict, the package's default"])
    held = literal["reproduced"] + literal["partly"] + default["reproduced"] + default["partly"]
    elsewhere = int(study_verdicts(tables_dir).contradicted.sum())
    return _filled(
        template("readme_verdict"),
        word="Reproduced" if literal["reproduced"] == literal["of"] else "Partly reproduced" if held else "Not reproduced",
        fraction=PAPER_STEPS // int(total.steps_per_run),
        literal=literal,
        literal_rest=_rest(literal),
        default=default,
        default_rest=_rest(default),
        elsewhere=f"; other studies: [{elsewhere} contradicted](REPRODUCTION.md#the-other-studies-verdicts)",
        paper_budget=paper_budget_clause(tables_dir),
        profile=profile,
        runs=int(total.runs),
        steps=int(total.steps_per_run),
    )


def paper_budget_clause(tables_dir: str) -> str:
    """The verdict line's second budget (issue 50, item 4): the literal claims judged at 7.8·10⁵ so far
    (``tables/paper_budget_claims``), or nothing before the first."""
    path = os.path.join(tables_dir, "paper_budget_claims.csv")
    counts = _counts(pd.read_csv(path).verdict) if os.path.exists(path) else {"of": 0}
    if not counts["of"]:
        return ""
    link = "[paper_budget](reproduction/paper_budget.md)"
    return f" At the paper's budget (seeds 5-7, {link}), the literal reading reproduces {counts['reproduced']} of {counts['of']} ({_rest(counts)})."


def findings_block(tables_dir: str) -> str:
    """The findings, each with its number, read from the shipped profile's tables (the README is the shipped profile's)."""
    perf = _read(tables_dir, "final_performance").set_index(["experiment", "policy"])
    literal = _read(tables_dir, "literal_final_performance").set_index(["experiment", "policy"])  # the literal column's runs
    held = _read(tables_dir, "heldout_q_switch")
    q = held[(held.seeds == "5-9") & held["test set"].str.startswith("held out")].iloc[0]
    variant = _read(tables_dir, "library_defaults").set_index("switch").loc["agent", "variant"]
    confirm = _read(tables_dir, "confirmation_ad_confirm")
    ad = confirm[(confirm.variant == variant) & (confirm.experiment == "agent_decision_sparse_eps002_lam2")].iloc[0]
    margins = _read(tables_dir, "margin_tradeoff")
    under = margins[margins.agent_share_mean < 0.1]
    zero = margins.iloc[0]
    ddpg = _read(tables_dir, "paper_ddpg").set_index(["experiment", "step"])
    plain_ddpg = _read(tables_dir, "paper_ddpg_verdicts").set_index("experiment").loc["q_switch_plain_sparse_eps002"]
    choice = _read(tables_dir, "earned_choice")
    name = earned.choice(choice)
    label, what = earned.CANDIDATES[name].split(", ", 1)
    check_earned_closed(tables_dir)
    return _filled(
        template("readme_findings"),
        plain=_spread(literal.loc[("q_switch_plain_sparse_eps002", "combined")], "goal rate"),
        ad_paper=_spread(literal.loc[("agent_decision_sparse_eps002_lam2", "combined")], "goal rate"),
        base_rate=f"{literal.loc[('q_switch_plain_sparse_eps002', 'baseline'), 'goal rate']:.2f}",
        q_goal=_spread(q, "π^c goal rate"),
        q_base=q["π^b goal rate"],
        q_seeds=_count(q, "seeds above π^b"),
        variant=variant,
        ad_goal=_spread(ad, "π^c goal rate"),
        ad_base=ad["π^b goal rate"],
        ad_seeds=_count(ad, "seeds above π^b"),
        zero=zero,
        zero_share=analysis.spread_text(zero.agent_share_mean, zero.agent_share_std),
        best=under.loc[under.goal_rate_mean.idxmax()],
        agent_only=_spread(perf.loc[("agent_only_dense_eps02", "agent")], "goal rate"),
        at_budget=ddpg.loc[("agent_only_dense_eps02", 120_000)],
        last=ddpg.loc[("agent_only_dense_eps02", 300_000)],
        q_verdict=plain_ddpg.verdict.split(":")[0],
        plain_ddpg=plain_ddpg,
        quorum=calibration.QUORUM,
        lunar=lunar_finding(tables_dir),
        car=_read(tables_dir, "do_no_harm").set_index(["task", "arm"]).loc[("Mountain Car + energy pumping", "Q switch, default rule")],
        label=label,
        what=what,
        confirmed=earned_confirmed(tables_dir),
    )


def check_earned_closed(tables_dir: str) -> None:
    """E's held-out confirmation is closed and not confirmed (decision 0047: a goal failed), as finding 7's title says; a
    table where no goal failed is not its runs'."""
    if not _read(tables_dir, "earned_confirm")["goal met"].eq("no").any():
        raise ValueError("E's held-out confirmation is closed and not confirmed, yet this table has no failed goal")


def earned_verdict(tables_dir: str, brief: bool = False) -> str:
    """:func:`shadowrl.report.earned_confirm.verdict`, read back from the confirmation's two tables; ``brief``: only
    where a goal failed, for finding 7, whose title gives the verdict."""
    rows, summary = _read(tables_dir, "do_no_harm_earned"), _read(tables_dir, "earned_confirm")
    if not brief:
        return earned_confirm.verdict(rows, summary)
    where = "; ".join(f"on {system.split(',')[0]} {harm}" for system, harm in earned_confirm.harmed(rows, summary).items())
    return f"; {where}, so the library keeps its gate" if where else ""


def earned_runs(table: pd.DataFrame) -> str:
    """ "k of n": the confirmation's runs done (its table's), of those its profile plans."""
    planned = sum(len(profiles.load(earned_confirm.PROFILE).config(e).seeds) for e in earned_confirm.SYSTEMS)
    return f"{int(table['seeds done'].sum())} of {planned}"


def earned_confirmed(tables_dir: str) -> str:
    """Finding 7's close: the confirmation's runs so far, the lander in wind and the systems where π^c never acted, from
    the confirmation's table."""
    table = _read(tables_dir, "earned_confirm").set_index("system")
    w = table.loc[earned_confirm.SYSTEMS[earned_confirm.WIND]]  # the wind runs are in
    n, fewer = int(w["seeds done"]), w["fewer deployed crashes"]  # "k of n", as the table shows it
    wind = f"wind gain {int(w['paired gain at 2 s.e.'])} of {n}, fewer deployed crashes {fewer} (goal {'met' if w['goal met'] == 'yes' else 'missed'}), budget broken {n - int(w['budget held'])} of {n}"
    signal = {earned_confirm.SYSTEMS[e]: has_failure_signal(earned_confirm.PROFILE, e) for e in earned_confirm.SYSTEMS}
    silent = [s for s in table.index if not signal[s] and table.loc[s, "agent share in training (mean ± std)"] == 0]
    systems = f"{len(silent)} system{'s' if len(silent) != 1 else ''}"
    never = f"; π^c never acted in the {systems} with no failure signal" if silent else ""
    done = f"Held out ({earned_runs(table)} runs): {wind}{never}"
    return f"{done}{earned_verdict(tables_dir, brief=True)} ([earned_confirm](reproduction/earned_confirm.md))."


def lunar_finding(tables_dir: str) -> str:
    """Finding 5: shadow mode where π^b is already good (the lunar lander in calm air), from its tables."""
    return f"**Where π^b is already good, shadow mode can do harm** {lunar_evidence(tables_dir)}"


def lunar_evidence(tables_dir: str) -> str:
    """The calm-air lander's numbers behind finding 5 (a profile without the lander, a smoke run: none yet)."""
    path = os.path.join(tables_dir, "lunar_lander_calm.csv")
    if not os.path.exists(path):
        return "(the lunar lander in calm air): no runs yet."
    calm = pd.read_csv(path).set_index("arm")
    paired = pd.read_csv(os.path.join(tables_dir, "lunar_lander_calm_paired.csv"))
    ad_arm = next(a for a in calm.index if a.startswith("agent decision"))
    q_arm = next(a for a in calm.index if a.startswith("Q switch"))
    ad_paired, q_paired = paired[paired.arm == ad_arm], paired[paired.arm == q_arm]
    return _filled(
        template("readme_lunar"),
        calm=calm.loc[ad_arm],
        losses=int((ad_paired.reading == "loss").sum()),
        seeds=len(ad_paired),
        acted=int(q_paired.episodes_agent_acted.max()),
        episodes=int(q_paired.episodes.max()),
    )


def claims_block(tables_dir: str) -> str:
    """The narrow claims table (:func:`shadowrl.report.document.narrow_claims`) and how many claims read SB3 2.2.1's DDPG."""
    summary = _read(tables_dir, "reproduction_summary")
    cells = summary["ours, the paper's reading"].astype(str)
    marked = [cells.str.contains(marker, regex=False) for marker in (LITERAL_AGENT_ONLY, LITERAL_SHADOW)]
    rest = summary[~(marked[0] | marked[1])]["verdict, the paper's reading"].eq("—")
    ours, none = int((~rest).sum()), int(rest.sum())
    return _filled(
        template("readme_claims"),
        table=analysis.compact_markdown(narrow_claims(render_summary(summary))),
        agent_only=int(marked[0].sum()),
        claims=len(summary),
        shadow=f", {int(marked[1].sum())} with the prefix (0048)" if marked[1].any() else "",
        rest="".join(part for part in (f", {ours} on ours" if ours else "", f", {none} with no literal run" if none else "")),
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


def rewrite(path: str, generated: dict[str, str]) -> str:
    """Rewrite the file's generated blocks (:func:`render`); returns the new text."""
    with open(path) as f:
        text = render(f.read(), generated)
    with open(path, "w") as f:
        f.write(text)
    return text


def update(tables_dir: str, profile: str, path: str = README) -> str:
    """Rewrite the README's generated blocks from ``tables_dir``."""
    return rewrite(path, blocks(tables_dir, profile))


def update_using(tables_dir: str, path: str = USING) -> str:
    """Rewrite docs/using.md's generated blocks from ``tables_dir``."""
    earned_line = f"{earned_verdict(tables_dir)} {earned_runs(_read(tables_dir, 'earned_confirm'))} runs are in."
    return rewrite(path, {"harm": harm_block(tables_dir), "earned": earned_line})


def harm_block(tables_dir: str) -> str:
    """docs/using.md's "what is not guaranteed": the lander in calm air, per arm, and today's shadow arms on every
    system, from the shipped profile's tables."""
    calm = lunar_lander.ARMS_TABLE.render(_read(tables_dir, "lunar_lander_calm"))
    today = do_no_harm.TODAY.render(_read(tables_dir, "do_no_harm"))
    return _filled(
        template("using_harm"),
        finding=lunar_finding(tables_dir),
        lander=calm[
            ["arm", "deployed return", "π^b return", "training crashes (π^b on the same starts)", "agent's share of π^c's test steps"]
        ].to_markdown(index=False),
        today=today[["task", "arm", "π^c worse than π^b", "π^c better", "regret per training episode"]].to_markdown(index=False),
    )


def _claims_with(summary: pd.DataFrame, column: str, verdicts: tuple[str, ...]) -> str:
    chosen = summary[summary[column].isin(verdicts)]
    return "; ".join(f"{c.rstrip('.')} ({v})" for c, v in zip(chosen.claim, chosen[column])) + "." if len(chosen) else "none."


def summary_block(tables_dir: str, profile: str) -> str:
    """REPRODUCTION.md's summary, in the shape of a replication report, from the generated tables."""
    summary = _read(tables_dir, "reproduction_summary")
    return _filled(
        template("summary"),
        verdict=verdict_block(tables_dir, profile),
        claims=len(summary),
        reproduced=_claims_with(summary, "verdict, the package's default", ("reproduced",)),
        failed=_claims_with(summary, "verdict, the paper's reading", ("not reproduced", "contradicted")),
        findings=lunar_evidence(tables_dir),
        determinism=determinism_text(tables_dir),
    )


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
    flips = f" ({named})" if named else ""
    return _filled(template("determinism"), runs=len(runs), differ=int((~runs["eval.csv identical"]).sum()), flipped=len(flipped), named=flips)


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
        other_studies = analysis.compact_markdown(study_verdicts(tables_dir))
        text = render(text, {"summary": summary_block(tables_dir, profile), "other_studies": other_studies})
        if os.path.exists(peers):
            block = _filled(template("peers"), header=STUDY_HEADER.format(profile=profile), block=peers_block(tables_dir))
            write_study_files(os.path.join(os.path.dirname(report), STUDY_DIR), {"peers": block})
    with open(report, "w") as f:
        f.write(text)
