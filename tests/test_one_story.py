"""One story across the documents (issue 50): every count the README's verdict line states is the claims tables' own,
and no document calls an arm "the default" unless it is the library's default.

The counts are recounted here from the shipped CSVs with a parser of this file's own, not the report's, and a mutation
check flips one verdict in a copy of the tables to show that the check fails when the tables and the text part.
"""

from __future__ import annotations

import os
import re
import shutil

import pandas as pd
import pytest

from shadowrl.report import readme

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLES = os.path.join(ROOT, "figures", "tables")


def _verdict_line() -> str:
    text = open(os.path.join(ROOT, "README.md")).read()
    return text.split("<!-- BEGIN generated: verdict -->", 1)[1].split("<!-- END generated: verdict -->", 1)[0]


def _stated(line: str) -> dict[str, int]:
    """The counts a verdict line states, by what they count."""
    readings = re.search(r"literal reading reproduces (\d+) of (\d+) \(([^)]*)\); the package's defaults (\d+) of (\d+) \(([^)]*)\)", line)
    assert readings, line
    stated = {}
    for reading, (k, n, rest) in (("literal", readings.groups()[:3]), ("default", readings.groups()[3:])):
        stated[f"{reading} reproduced"], stated[f"{reading} of"] = int(k), int(n)
        for part in rest.split(", "):
            count, verdict = part.split(" ", 1)
            stated[f"{reading} {verdict}"] = int(count)
    budget = re.search(r"At the paper's budget [^)]*\)\), the literal reading reproduces (\d+) of (\d+) \(([^)]*)\)", line)
    if budget:
        stated["paper's budget reproduced"], stated["paper's budget of"] = int(budget.group(1)), int(budget.group(2))
        for part in budget.group(3).split(", "):
            count, verdict = part.split(" ", 1)
            stated[f"paper's budget {verdict}"] = int(count)
    elsewhere = re.search(r"; other studies: \[(\d+) contradicted\]", line)
    assert elsewhere, line
    stated["elsewhere"] = int(elsewhere.group(1))
    return stated


def _stated_per_study() -> dict[str, int]:
    """The contradicted verdicts REPRODUCTION.md's table of the other studies states, by study."""
    text = open(os.path.join(ROOT, "REPRODUCTION.md")).read().split("## The other studies' verdicts", 1)[1]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^\| \[([^\]]+)\]\([^)]*\) \| [^|]* \| \d+ \| (\d+) \|$", text, re.M)}


def _tally(reading: str, judged: pd.Series) -> dict[str, int]:
    """One reading's counts as the line states them: how many are judged, and each verdict (the last two only where they occur)."""
    counts = {f"{reading} of": len(judged)}
    for verdict in ("reproduced", "partly", "contradicted", "not reproduced", "not testable at this budget"):
        if verdict in ("reproduced", "partly", "contradicted") or (judged == verdict).any():
            counts[f"{reading} {verdict}"] = int((judged == verdict).sum())
    return counts


def _recount(tables_dir: str) -> dict[str, int]:
    """The same counts, read from the tables by this test's own reading of them."""
    summary = pd.read_csv(os.path.join(tables_dir, "reproduction_summary.csv"))
    counts = {}
    for reading, column in (("literal", "verdict, the paper's reading"), ("default", "verdict, the package's default")):
        counts.update(_tally(reading, summary[column][summary[column] != "—"]))
    budget = pd.read_csv(os.path.join(tables_dir, "paper_budget_claims.csv")).verdict
    if len(budget):
        counts.update(_tally("paper's budget", budget))
    counts["elsewhere"] = sum(_recount_per_study(tables_dir).values())
    return counts


def _recount_per_study(tables_dir: str) -> dict[str, int]:
    counts = {}
    for name, (study, _) in readme.STUDY_CLAIM_TABLES.items():
        label = re.match(r"\[([^\]]+)\]", study).group(1)
        text = open(os.path.join(tables_dir, f"{name}.csv")).read()
        counts[label] = len(re.findall(r"(^|,)\"?contradicted", text, re.M))
    return counts


def test_every_count_in_the_readme_verdict_is_the_tables_own():
    assert _stated(_verdict_line()) == _recount(TABLES)


def test_every_study_count_in_reproduction_is_the_tables_own():
    """The other studies' contradicted verdicts, which the verdict line sums, each as REPRODUCTION.md states it."""
    assert _stated_per_study() == _recount_per_study(TABLES)


def test_the_check_fails_when_one_verdict_is_flipped(tmp_path):
    """Mutation: one "partly" of the claims table becomes "contradicted" in a copy; the shipped line no longer matches
    the copy, and the line written from the copy states the new count."""
    shutil.copytree(TABLES, tmp_path / "tables")
    path = tmp_path / "tables" / "reproduction_summary.csv"
    summary = pd.read_csv(path)
    column = "verdict, the package's default"
    row = summary.index[summary[column] == "partly"][0]
    summary.loc[row, column] = "contradicted"
    summary.to_csv(path, index=False)
    assert _stated(_verdict_line()) != _recount(str(tmp_path / "tables"))
    rewritten = readme.verdict_block(str(tmp_path / "tables"), "reduced")
    assert _stated(rewritten) == _recount(str(tmp_path / "tables"))
    assert _stated(rewritten)["default contradicted"] == _stated(_verdict_line())["default contradicted"] + 1


def test_the_verdict_line_counts_the_paper_budget_verdicts_once_any_is_in(tmp_path):
    """Issue 50, item 4: once a claim is judged at 7.8·10⁵ the verdict line says so, with the counts of that table; the
    shipped table may still be empty (no claim has all its runs in), and then the line says nothing of that budget."""
    shutil.copytree(TABLES, tmp_path / "tables")
    shipped = pd.read_csv(tmp_path / "tables" / "paper_budget_claims.csv")
    assert ("At the paper's budget" in _verdict_line()) == bool(len(shipped))
    rows = ["reproduced", "not testable at this budget", "partly"]
    pd.DataFrame({"claim": [f"claim {i}" for i in range(3)], "verdict": rows}).to_csv(tmp_path / "tables" / "paper_budget_claims.csv", index=False)
    rewritten = readme.verdict_block(str(tmp_path / "tables"), "reduced")
    assert "At the paper's budget (seeds 5-7, [paper_budget](reproduction/paper_budget.md))" in rewritten
    assert _stated(rewritten) == _recount(str(tmp_path / "tables"))
    assert _stated(rewritten)["paper's budget reproduced"] == 1 and _stated(rewritten)["paper's budget of"] == 3


def test_the_readme_has_room_for_the_paper_budget_clause(tmp_path):
    """The README's budget (8,000 bytes) holds the verdict line's paper-budget clause at its longest, every verdict kind
    among the 6 claims it judges, before its first claim lands (a later session's make test would fail otherwise)."""
    shutil.copytree(TABLES, tmp_path / "tables")
    verdicts = ["reproduced", "partly", "contradicted", "not reproduced", "not testable at this budget", "partly"]
    pd.DataFrame({"claim": [f"claim {i}" for i in range(6)], "verdict": verdicts}).to_csv(
        tmp_path / "tables" / "paper_budget_claims.csv", index=False
    )
    longest = readme.verdict_block(str(tmp_path / "tables"), "reduced")
    shipped = readme.verdict_block(TABLES, "reduced")
    size = len(open(os.path.join(ROOT, "README.md")).read().encode())
    assert size - len(shipped.encode()) + len(longest.encode()) <= 8_000


TD3_ARMS = re.compile(r"td3_invert_linear|AgentDecisionTD3|TD3 form|\bTD3\b")


def clauses(text: str) -> list[str]:
    """Sentences cut at punctuation, table cells and "and": the span within which a word names one arm."""
    return [c for c in re.split(r"[.;:,|()\n]| and ", text) if c.strip()]


@pytest.mark.parametrize("document", ["README.md", "REPRODUCTION.md", "docs/using.md"])
def test_no_document_calls_a_non_default_arm_the_default(document):
    """ "Default" means the library's default class and settings (``AgentDecisionDDPG``, the default Q rule); no clause
    that says "default" names a TD3 arm (issue 50 found agent decision's TD3 form called the package's defaults)."""
    text = open(os.path.join(ROOT, document)).read()
    wrong = [c.strip() for c in clauses(text) if re.search(r"\bdefaults?\b", c, re.I) and TD3_ARMS.search(c) and "not the default" not in c]
    assert not wrong, (document, wrong[:3])


def test_every_executed_figure_notebook_shows_a_figure_and_reproduction_md_embeds_three():
    """Issue 50: a notebook whose figure printed as text (a list of Image objects) or was never displayed fails here."""
    import json

    folder = os.path.join(ROOT, "notebooks", "executed")
    for name in sorted(n for n in os.listdir(folder) if n.endswith(".ipynb")):
        cells = json.load(open(os.path.join(folder, name)))["cells"]
        outputs = [o for c in cells if c["cell_type"] == "code" for o in c.get("outputs", [])]
        assert any("image/png" in o.get("data", {}) for o in outputs), f"{name} shows no figure"
    report = open(os.path.join(ROOT, "REPRODUCTION.md")).read()
    assert len(re.findall(r"!\[[^\]]*\]\(figures/[^)]+\.png\)", report)) >= 3


def test_the_claims_note_counts_the_literal_claims_per_ddpg_reading(tmp_path):
    """The README's claims note counts, from the summary table, the literal claims run under SB3 2.2.1's DDPG without the
    prefix (decision 0036) and with it (the shadow arms, decision 0048)."""
    import pandas as pd

    from shadowrl.report import readme
    from shadowrl.report.reproduction import LITERAL_AGENT_ONLY, LITERAL_SHADOW

    summary = pd.read_csv(os.path.join(ROOT, "figures", "tables", "reproduction_summary.csv"))
    column = "ours, the paper's reading"

    def count(marker: str) -> int:
        return int(summary[column].astype(str).str.contains(marker, regex=False).sum())

    def note(shadow: int) -> str:
        prefix = f", {shadow} with the prefix (0048)" if shadow else ""
        cells = summary[column].astype(str)
        rest = summary[~cells.str.contains(LITERAL_AGENT_ONLY, regex=False) & ~cells.str.contains(LITERAL_SHADOW, regex=False)]
        none = int((rest["verdict, the paper's reading"] == "—").sum())
        tail = (f", {len(rest) - none} on ours" if len(rest) > none else "") + (f", {none} with no literal run" if none else "")
        return f"Literal: {count(LITERAL_AGENT_ONLY)} of {len(summary)} claims on SB3 2.2.1's DDPG defaults (no π^b prefix; decision 0036){prefix}{tail}."

    assert note(count(LITERAL_SHADOW)) in readme.claims_block(os.path.join(ROOT, "figures", "tables"))
    other = summary.index[~summary[column].astype(str).str.contains(LITERAL_SHADOW, regex=False)][0]
    shadow = count(LITERAL_SHADOW)
    summary.loc[other, column] = f"π^c goal rate 0.10 ({LITERAL_SHADOW})"  # one more claim read from the shadow arms
    summary.to_csv(tmp_path / "reproduction_summary.csv", index=False)
    assert note(count(LITERAL_SHADOW)) in readme.claims_block(str(tmp_path)) and count(LITERAL_SHADOW) == shadow + 1
