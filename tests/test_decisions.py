"""The decision records (issue 51): docs/decisions/NNNN-short-title.md, their front matter, the generated index
docs/decisions.md, and the ids the sources cite (``decision NNNN``, ``docs/decisions/NNNN-short-title.md``)."""

import importlib.util
import os
import re
import sys

import pytest

from shadowrl.report import decisions

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DECISIONS = os.path.join(ROOT, "docs", "decisions")

CITED = re.compile(r"\bdecision\s+(\d{4})\b|\bdecisions/(\d{4})((?:-[a-z0-9]+)*)\.md")
"""A citation of a record: the form ``scripts/cite_decisions.py`` writes (``decision 0042 (docs/decisions/0042-x.md)``,
``[decision 0042](decisions/0042-x.md)``), and any link to a record's file."""
SKIP_DIRS = {"data", "build", "node_modules", "__pycache__"}
SOURCE_EXTS = (".py", ".md", ".yaml", ".yml", ".ipynb", ".sh", ".tex", ".txt", ".toml", ".cfg")
SKIP_FILES = {os.path.abspath(__file__)}
"""This file cites missing records on purpose, to show that the check fails on them."""


@pytest.fixture(scope="module")
def recs():
    return decisions.records(DECISIONS)


def test_every_record_has_its_front_matter_and_its_id_is_its_file_name(recs):
    assert len(recs) >= 40, len(recs)
    for r in recs:
        for field in decisions.FIELDS:
            assert r.get(field), f"{r['file']}: no {field}"
        m = decisions.RECORD_NAME.match(r["file"])
        assert m and m.group(1) == r["id"], (r["file"], r["id"])
        assert r["status"] in decisions.STATUSES, (r["file"], r["status"])
        assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", r["date"]), (r["file"], r["date"])
        assert re.fullmatch(r"[0-9a-f]{7,40}", r["commit"]), (r["file"], r["commit"])
        assert isinstance(r["governs"], list) and all(isinstance(g, str) and g for g in r["governs"]), r["file"]
    ids = [r["id"] for r in recs]
    assert ids == [f"{n:04d}" for n in range(1, len(ids) + 1)], "ids are unique and consecutive from 0001"


def test_every_record_is_context_decision_consequences_under_its_title(recs):
    for r in recs:
        m = re.fullmatch(r"# (.+?)\n\n## Context\n\n(.+?)\n\n## Decision\n\n(.+)\n\n## Consequences\n\n(.+)\n", r["body"], re.S)
        assert m, f"{r['file']}: not '# title', then Context, Decision and Consequences"
        assert m.group(1) == r["title"], r["file"]
        assert "\n## " not in m.group(3), f"{r['file']}: a ## heading inside its Decision part"


def test_amendments_link_both_ways(recs):
    by_id = {r["id"]: r for r in recs}
    for r in recs:
        amends = r.get("amends")
        if amends:
            assert amends in by_id and amends < r["id"], (r["file"], amends)
            assert r["id"] in by_id[amends].get("amended_by", []), f"{amends} does not list {r['id']} in amended_by"
            assert f"({by_id[amends]['file']})" in r["body"], f"{r['file']} does not link back to {amends}"
        for later in r.get("amended_by", []):
            assert later in by_id and by_id[later].get("amends") == r["id"], (r["file"], later)
        if r["status"] == "amended":
            assert r.get("amended_by"), f"{r['file']}: amended, by no record"


def test_every_link_of_a_record_lands(recs):
    for r in recs:
        for target in re.findall(r"\]\(([^)\s]+)\)", r["body"]):
            if re.match(r"^[a-z]+:", target):
                continue
            path = os.path.normpath(os.path.join(DECISIONS, target.split("#")[0]))
            assert os.path.exists(path), (r["file"], target)


def test_the_index_is_generated_from_the_records():
    with open(os.path.join(ROOT, "docs", "decisions.md"), encoding="utf-8") as f:
        committed = f.read()
    assert committed == decisions.index(DECISIONS), "docs/decisions.md is stale: python -m shadowrl.report.decisions"


def _cited(text: str) -> list[tuple[str, str]]:
    """(id, file name or "") of each citation of a record in ``text``."""
    return [(a or b, f"{b}{slug}.md" if b and slug else "") for a, b, slug in CITED.findall(text)]


def missing_citations(text: str, recs: list[dict]) -> list[str]:
    """The citations in ``text`` of a record that does not exist: an unknown id, or a known id under another name."""
    files = {r["id"]: r["file"] for r in recs}
    return [f"{i} ({name})" if name else i for i, name in _cited(text) if i not in files or (name and files[i] != name)]


def _sources():
    for base, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith(".") and not d.endswith(".egg-info")]
        for name in files:
            path = os.path.join(base, name)
            if name.endswith(SOURCE_EXTS) and os.path.abspath(path) not in SKIP_FILES:
                yield path


def test_every_cited_decision_exists(recs):
    problems = []
    for path in _sources():
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        problems += [f"{os.path.relpath(path, ROOT)}: {m}" for m in missing_citations(text, recs)]
    assert not problems, "citations of records that do not exist:\n" + "\n".join(problems)


def test_a_missing_or_misnamed_record_is_caught(recs):
    """The check above can fail: an unknown id, and a known id under a file name that is not its own."""
    first = recs[0]
    assert missing_citations(f"see decision {first['id']} (docs/decisions/{first['file']})", recs) == []
    assert missing_citations("see decision 9999 (docs/decisions/9999-no-such-record.md)", recs) == ["9999", "9999 (9999-no-such-record.md)"]
    assert missing_citations(f"[decision\n{first['id']}](decisions/{first['id']}-renamed.md)", recs) == [f"{first['id']} ({first['id']}-renamed.md)"]


def _rewriter():
    spec = importlib.util.spec_from_file_location("cite_decisions", os.path.join(ROOT, "scripts", "cite_decisions.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_the_rewriter_cites_by_id_and_lists_what_it_cannot(recs):
    """scripts/cite_decisions.py on a few forms of the old citation: each result cites a record that exists."""
    cite = _rewriter()
    resolver = cite.Resolver(DECISIONS)
    by_title = {r["title"]: r for r in recs}
    lander = next(r for t, r in by_title.items() if t.startswith("The lunar lander"))
    form = f"decision {lander['id']} (docs/decisions/{lander['file']})"

    def rewrite(path, text):
        cits = cite.citations(path, text, resolver)
        for c in sorted((c for c in cits if c.new), key=lambda c: c.start, reverse=True):
            text = text[: c.start] + c.new + text[c.end :]
        return text, [c.problem for c in cits if not c.new]

    assert rewrite("x.py", 'rules (docs/decisions.md, "The lunar lander").') == (f"rules ({form}).", [])
    assert rewrite("x.py", 'rules docs/decisions.md ("The lunar lander") wrote') == (f"rules {form} wrote", [])
    assert rewrite("x.py", 'docs/decisions.md\'s "The lunar lander", written') == (f"{form}, written", [])
    text, _ = rewrite("x.py", '"""rules (docs/decisions.md, "The lunar\n    lander")."""')
    assert text == f'"""rules (decision {lander["id"]}\n    (docs/decisions/{lander["file"]}))."""'
    text, _ = rewrite("x.py", "x = ('a (docs/decisions.md, \"The '\n     \"lunar lander\\\"); b')")
    assert text == f"x = ('a (decision {lander['id']} '\n     \"(docs/decisions/{lander['file']})); b')"
    text, _ = rewrite("docs/x.md", 'see (docs/decisions.md, "The lunar lander")')
    assert text == f"see ([decision {lander['id']}](decisions/{lander['file']}))"
    text, problems = rewrite("x.py", 'see docs/decisions.md; or docs/decisions.md, "No such title"')
    assert text == 'see docs/decisions.md; or docs/decisions.md, "No such title"' and len(problems) == 2
    assert missing_citations(text + form, recs) == []
