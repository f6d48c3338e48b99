"""The numbers in docs/ are the scripts' output on the shipped data: every pasted table row is checked.

The README's numbers are generated (``tests/test_regeneration.py``); the design documents paste the
output of the study scripts. Here each script runs again on ``data/`` and every docs table row whose
key cells match one of its rows must equal it cell for cell, so a rerun study or a changed analysis
that is not pasted back fails. Each check must match a minimum number of rows, so it cannot pass on
an empty document.
"""

import contextlib
import io
import os
import runpy
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _rows(markdown: str) -> list[list[str]]:
    return [_cells(line) for line in markdown.splitlines() if line.startswith("|") and not set(line) <= set("|:- ")]


def _run_script(name: str, *args: str) -> str:
    out = io.StringIO()
    argv = sys.argv
    sys.argv = [name, *args]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            runpy.run_path(os.path.join(ROOT, "scripts", name), run_name="__main__")
    finally:
        sys.argv = argv
    return out.getvalue()


def _check(doc: str, script_output: str, key_cells: int, minimum: int) -> None:
    with open(os.path.join(ROOT, doc)) as f:
        doc_rows = _rows(f.read())
    tables = [t for t in script_output.split("\n\n") if t.strip().startswith("|") or "\n|" in t]
    produced = {tuple(r[:key_cells]): r for t in tables for r in _rows(t)[1:]}  # each table without its header
    matched = [r for r in doc_rows if tuple(r[:key_cells]) in produced and len(r) == len(produced[tuple(r[:key_cells])])]
    assert len(matched) >= minimum, f"{doc}: only {len(matched)} rows found for the script's keys {sorted(produced)}"
    for row in matched:
        want = produced[tuple(row[:key_cells])]
        assert all(_same(d, w) for d, w in zip(row, want)), f"{doc} is stale for {row[:key_cells]}:\n  doc:    {row}\n  script: {want}"


def _same(doc_cell: str, script_cell: str) -> bool:
    """Equal text, or the same number at the doc's precision (a table printer writes 0.00 as 0)."""
    if doc_cell == script_cell:
        return True
    try:
        d, w = float(doc_cell), float(script_cell)
    except ValueError:
        return doc_cell in ("–", "-") and script_cell in ("–", "-", "nan", "")
    decimals = len(doc_cell.split(".")[1]) if "." in doc_cell else 0
    return round(w, decimals) == d


def test_q_switch_doc_tables_are_the_study_output(monkeypatch):
    monkeypatch.chdir(ROOT)
    _check("docs/q_switch.md", _run_script("summarize_study.py", "data/reduced"), key_cells=1, minimum=2)
    _check("docs/q_switch.md", _run_script("summarize_study.py", "data/studies/q_switch"), key_cells=1, minimum=3)


@pytest.mark.timeout(300)
def test_obs_rescale_doc_table_is_the_comparison_output(monkeypatch):
    monkeypatch.chdir(ROOT)
    out = _run_script(
        "compare_profiles.py",
        "--profiles",
        "reduced",
        "obs_rescale",
        "--step",
        "50000",
        "--experiments",
        "agent_decision_dense_eps02",
        "agent_only_dense_eps002",
    )
    _check("docs/decisions/0006-observations-not-rescaled.md", out, key_cells=2, minimum=4)


def _defaults_table() -> list[dict[str, str]]:
    text = open(os.path.join(ROOT, "docs", "using.md")).read()
    section = text.split("## Every default, and its evidence", 1)[1].split("\n## ", 1)[0]
    rows = _rows(section)
    header, body = rows[0], rows[1:]
    return [dict(zip(header, r)) for r in body]


def test_every_default_in_using_md_is_the_code_s():
    """docs/using.md's defaults table against the signatures, and each preset-filled value against a learner built
    with the default preset (issue 40): a changed default that the document does not follow fails here."""
    import ast
    import inspect
    import re

    import gymnasium as gym
    import numpy as np

    import shadowrl

    def controller(obs):
        return np.zeros((len(obs), 1))

    rows = _defaults_table()
    assert len(rows) >= 20, len(rows)
    q = shadowrl.ShadowDDPG("MlpPolicy", shadowrl.make_shadow_env(gym.make("Pendulum-v1"), controller), baseline=controller)
    ad_env = shadowrl.make_shadow_env(gym.make("Pendulum-v1"), controller, switch="agent")
    ad = shadowrl.AgentDecisionDDPG("MlpPolicy", ad_env)

    def sigma(model):
        return None if model.action_noise is None else float(model.action_noise._sigma[0])

    built = {
        "q": {
            "gate": "episode" if q.gate is not None else None,
            "learning_starts": q.learning_starts,
            "action_noise": sigma(q),
            "q_bootstrap": q.q_rule.bootstrap,
            "q_reduction": q.q_rule.reduction,
            "q_margin": q.q_rule.margin,
            "q_critic": q.q_rule.critic,
            'policy_kwargs["n_critics"]': q.critic.n_critics,
        },
        "agent": {
            "decision_gradient": ad.decision_gradient,
            'policy_kwargs["n_critics"]': ad.critic.n_critics,
            "gate": "episode" if ad.gate is not None else None,
            "learning_starts": ad.learning_starts,
            "action_noise": sigma(ad),
        },
    }
    for row in rows:
        names = re.findall(r"`(\w+)`", row["class or function"])
        argument = row["argument"].strip("`")
        literals = re.findall(r"`([^`]+)`", row["default"])
        assert names and literals, row
        for name in names:
            obj = getattr(shadowrl, name)
            params = inspect.signature(obj).parameters
            if argument.startswith("policy_kwargs"):
                assert params["policy_kwargs"].default is None, (name, argument)
            else:
                assert argument in params, f"docs/using.md names {name}({argument}), which the code lacks"
                default = params[argument].default
                shown = literals[0]
                if shown.endswith("()"):
                    assert repr(default) == repr(getattr(shadowrl, shown[:-2])()), (name, argument, default)
                else:
                    assert default == ast.literal_eval(shown), f"{name}({argument}) defaults to {default!r}, docs/using.md says {shown}"
            if "(preset)" in row["default"]:
                switch = "q" if name.startswith("Shadow") else "agent"
                if name in ("ShadowDDPG", "AgentDecisionDDPG"):
                    assert built[switch][argument] == ast.literal_eval(literals[1]), (name, argument, built[switch][argument])


def test_every_script_is_named_by_the_section_it_feeds():
    """scripts/README.md lists every script with the document section it feeds; each named section is a heading of
    that document, so a script whose section was removed or renamed shows up here."""
    import re

    root = ROOT
    with open(os.path.join(root, "scripts", "README.md")) as f:
        rows = dict(re.findall(r"^\| `([^`]+)` \| (.+) \|$", f.read(), flags=re.M))
    scripts = sorted(n for n in os.listdir(os.path.join(root, "scripts")) if n.endswith((".py", ".sh")))
    assert sorted(rows) == scripts
    for script, feeds in rows.items():
        for doc, section in re.findall(r"(docs/[\w.]+\.md), \"([^\"]+)\"", feeds):
            with open(os.path.join(root, doc)) as f:
                headings = [line.lstrip("#").strip() for line in f if line.startswith("#")]
            assert any(h.startswith(section) for h in headings), f"{script}: {doc} has no section {section!r}"
        for record in re.findall(r"\]\(\.\./(docs/decisions/\d{4}-[\w-]+\.md)\)", feeds):  # a decision record it feeds
            assert os.path.exists(os.path.join(root, record)), f"{script}: no record {record}"
        assert "docs/" in feeds or "data/" in feeds or feeds.startswith("no document"), script


def test_every_report_template_is_a_shipped_file():
    """The documents' fixed text lives in ``shadowrl/report/templates/*.md`` (package data): each one the code loads exists."""
    import glob
    import re

    names = set()
    for path in glob.glob(os.path.join(ROOT, "shadowrl", "report", "*.py")):
        names |= set(re.findall(r'template\("([a-z_]+)"\)', open(path).read()))
    assert names, "no template loaded"
    for name in names:
        assert os.path.exists(os.path.join(ROOT, "shadowrl", "report", "templates", f"{name}.md")), name
    assert '"shadowrl.report" = ["templates/*.md"]' in open(os.path.join(ROOT, "pyproject.toml")).read()
