"""Rewrite the citations of the old single-file log, docs/decisions.md, as citations of a record by its id (issue 51).

The log was cited by the title of a section: ``docs/decisions.md, "DDPG settings"``, ``docs/decisions.md ("DDPG
settings")``, ``docs/decisions.md's "DDPG settings"``, a title that may run on to the next line. Each decision is now a
record with an id (docs/decisions/NNNN-short-title.md), so a citation names the record:

- ``decision 0005 (docs/decisions/0005-ddpg-settings.md)`` in code, docstrings, comments, profiles, templates (their
  output lands in other folders) and notebooks;
- ``[decision 0005](decisions/0005-ddpg-settings.md)``, a link relative to the file, in the other Markdown files.

How a quoted title is resolved, the first rule that gives one record wins:

1. a record's title, the start of exactly one record's title, or a part of exactly one (10 characters or more): the
   path and the title are replaced by the record (the id and the file name say what the title said);
2. a ``###`` heading kept inside one record (cited with its anchor), or the start of a bold paragraph (``**...``) of
   exactly one record: the path is replaced by the record and the quoted name stays, since it names a part of it.

Left as they are, and listed: a citation without a title (``(docs/decisions.md)``), a title that matches no record or
several, and a citation inside a Markdown block generated from code (``<!-- BEGIN generated: ... -->``; its source
is rewritten instead). Run ``--dry-run`` first; after a real run, ``ruff format`` the Python files it changed (a longer
line may reflow) and ``make figures`` (the report's strings and templates cite records too).

    python scripts/cite_decisions.py --dry-run   # every planned replacement (file, line, old, new) and every unresolved citation
    python scripts/cite_decisions.py             # apply them
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections import Counter
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from shadowrl.report.decisions import records  # noqa: E402

DECISIONS = os.path.join(ROOT, "docs", "decisions")
OLD = "docs/decisions.md"
SELF = {"scripts/cite_decisions.py", "tests/test_decisions.py", "shadowrl/report/decisions.py", "docs/decisions.md"}
"""Files that name the old log on purpose: this rewriter, its test, the index's generator and the index itself."""
TEMPLATES = "shadowrl/report/templates/"
"""Markdown whose output lands elsewhere (REPRODUCTION.md, reproduction/): cited in the plain form, not by a link."""
TEXT = (".py", ".md", ".yaml", ".yml", ".sh", ".ipynb")

# What may stand between two lines of one title: a JSON string's end and the next one's start (.ipynb), a Python
# string literal's end and the next one's start, a comment's continuation, or a plain line break with indentation.
JUNK = re.compile(r'\\n",\n[ \t]*"|["\']\n[ \t]*[rRbBuUfF]{0,2}["\']|\n[ \t]*#[ \t]?|\n[ \t]*')
SEPARATORS = ("'s ", ", ", " (", " ", ",")
MAX_TITLE = 200


def sources(root: str = ROOT) -> list[str]:
    """The files that cite decisions, relative to ``root``: shadowrl/ (code, templates, profiles), scripts/, tests/,
    benchmarks/, the notebooks (not notebooks/executed/, which is regenerated) and docs/*.md."""
    out = []
    for top in ("shadowrl", "scripts", "tests", "benchmarks"):
        for base, dirs, files in os.walk(os.path.join(root, top)):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
            out += [os.path.relpath(os.path.join(base, f), root) for f in sorted(files) if f.endswith(TEXT)]
    for top, exts in (("notebooks", (".py", ".ipynb")), ("docs", (".md",))):
        folder = os.path.join(root, top)
        if os.path.isdir(folder):
            out += [f"{top}/{f}" for f in sorted(os.listdir(folder)) if f.endswith(exts) and os.path.isfile(os.path.join(folder, f))]
    return [p.replace(os.sep, "/") for p in out if p.replace(os.sep, "/") not in SELF]


def anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _norm(text: str) -> str:
    return " ".join(text.replace('\\"', '"').replace("\\'", "'").split())


@dataclass
class Target:
    """What a quoted title resolved to: a record, and the part of it if the title names one."""

    id: str
    file: str
    how: str  # "title", "title prefix", "part of a title", "subsection", "bold paragraph"
    anchor: str = ""

    @property
    def keeps_title(self) -> bool:
        return self.how in ("subsection", "bold paragraph")


class Resolver:
    """Quoted titles of the old log to records, by the rules in the module's docstring."""

    def __init__(self, decisions_dir: str = DECISIONS):
        self.recs = records(decisions_dir)
        self.parts = {}
        for r in self.recs:
            decision = r["body"].split("\n## Decision\n", 1)[-1].rsplit("\n## Consequences\n", 1)[0]
            self.parts[r["id"]] = decision

    def resolve(self, title: str) -> Target | str:
        """The record a quoted title cites, or why there is none."""
        t = _norm(title)
        if not t:
            return "empty title"
        for how, test in (
            ("title", lambda r: _norm(r["title"]) == t),
            ("title prefix", lambda r: _norm(r["title"]).startswith(t)),
            ("part of a title", lambda r: len(t) >= 10 and t in _norm(r["title"])),
        ):
            hits = [r for r in self.recs if test(r)]
            if len(hits) == 1:
                return Target(hits[0]["id"], hits[0]["file"], how)
            if len(hits) > 1:
                return "several records: " + ", ".join(r["id"] for r in hits)
        subs = [(r, h) for r in self.recs for h in re.findall(r"^### (.+)$", self.parts[r["id"]], re.M) if _norm(h).startswith(t)]
        if len(subs) == 1:
            r, h = subs[0]
            return Target(r["id"], r["file"], "subsection", anchor(h))
        if len(subs) > 1:
            return "several subsections: " + ", ".join(r["id"] for r, _ in subs)
        bold = [r for r in self.recs if re.search(r"\*\*" + re.escape(t), " ".join(self.parts[r["id"]].split()))]
        if len(bold) == 1:
            return Target(bold[0]["id"], bold[0]["file"], "bold paragraph")
        if len(bold) > 1:
            return "a bold paragraph of several records: " + ", ".join(r["id"] for r in bold)
        return "no record's title, subsection or bold paragraph starts with it"


@dataclass
class Citation:
    path: str
    line: int
    start: int
    end: int
    old: str
    new: str = ""
    title: str = ""
    problem: str = ""
    how: str = ""
    shown: tuple[str, str] | None = None
    """What the dry run shows, where the replacement leaves the quoted title after it: (old, new) with the title."""


def _generated_blocks(text: str) -> list[tuple[int, int]]:
    return [(m.start(), m.end()) for m in re.finditer(r"<!-- BEGIN generated:.*?<!-- END generated:[^>]*-->", text, re.S)]


def _read_title(text: str, i: int) -> tuple[str, int, list[str]] | None:
    """The quoted title that opens at ``text[i]`` (``"`` or ``\\"``): its text, the index after its closing quote, and
    the line joints inside it; None if no closing quote comes within ``MAX_TITLE`` characters."""
    i += 2 if text.startswith('\\"', i) else 1
    chars, joints = [], []
    while i < len(text) and len(chars) <= MAX_TITLE:
        if text[i] in "\"'\n\\":
            m = JUNK.match(text, i)
            if m and "\n" in m.group(0):
                joints.append(m.group(0))
                chars.append(" ")
                i = m.end()
                continue
        if text.startswith('\\"', i):
            return "".join(chars), i + 2, joints
        if text[i] == '"':
            return "".join(chars), i + 1, joints
        chars.append(text[i])
        i += 1
    return None


def _form(target: Target, path: str, joint: str) -> str:
    """The citation of ``target`` as written in ``path``; ``joint`` is a line break to keep inside it (or "")."""
    file = f"docs/decisions/{target.file}" + (f"#{target.anchor}" if target.anchor else "")
    if path.endswith(".md") and not path.startswith(TEMPLATES):
        rel = os.path.relpath(os.path.join(DECISIONS, target.file), os.path.join(ROOT, os.path.dirname(path))).replace(os.sep, "/")
        rel += f"#{target.anchor}" if target.anchor else ""
        return f"[decision{joint or ' '}{target.id}]({rel})"
    if not joint:
        return f"decision {target.id} ({file})"
    space = " " if joint[0] in "\"'" else ""  # a joint between two string literals adds no space of its own
    return f"decision {target.id}{space}{joint}({file})"


def citations(path: str, text: str, resolver: Resolver) -> list[Citation]:
    """Every citation of the old log in one file, each with its replacement or the reason it has none."""
    out = []
    generated = _generated_blocks(text) if path.endswith(".md") else []
    for m in re.finditer(re.escape(OLD), text):
        start, end = m.start(), m.end()
        ticks = len(text[:start]) - len(text[:start].rstrip("`"))
        if ticks and text[end : end + ticks] == "`" * ticks:
            start, end = start - ticks, end + ticks
        line = text.count("\n", 0, start) + 1
        cit = Citation(path, line, start, end, text[start:end])
        out.append(cit)
        if any(a <= start < b for a, b in generated):
            cit.problem = "inside a generated block: rewrite the code that writes it"
            continue
        sep = next((s for s in SEPARATORS if text.startswith(s, end)), None)
        i = end + len(sep) if sep else end
        joints = []
        lead = JUNK.match(text, i) if sep else None
        if lead and "\n" in lead.group(0):
            joints.append(lead.group(0))  # the title opens on the next line, or in the next string literal
            i = lead.end()
        if not sep or not (text.startswith('"', i) or text.startswith('\\"', i)):
            cit.problem = "no title: cites the whole log"
            cit.old = _context(text, start, end)
            continue
        read = _read_title(text, i)
        if read is None:
            cit.problem = "a quote that does not close"
            cit.old = _context(text, start, end)
            continue
        title, after, inner = read
        joints += inner
        cit.title = _norm(title)
        target = resolver.resolve(title)
        if isinstance(target, str):
            cit.problem = f"{target}: {cit.title!r}"
            cit.old = text[start:after]
            continue
        cit.how = f"{target.how} of {target.id}"
        if target.keeps_title:
            cit.new = _form(target, path, "")
            cit.shown = (text[start:after], cit.new + text[end:after])
            continue
        if sep == " (":
            if not text.startswith(")", after):
                cit.how += " (the parenthesis goes on, so the title stays)"
                cit.new = _form(Target(target.id, target.file, target.how), path, "")
                cit.shown = (text[start:after], cit.new + text[end:after])
                continue
            after += 1
        cit.end = after
        cit.old = text[start:after]
        cit.new = _form(target, path, joints[0] if joints else "")
    return out


def _context(text: str, start: int, end: int, width: int = 40) -> str:
    return text[max(0, start - width) : end + width].replace("\n", "⏎")


def _show(s: str) -> str:
    return s.replace("\n", "⏎")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dry-run", action="store_true", help="print the planned replacements and the unresolved citations; change nothing")
    args = ap.parse_args(argv)
    resolver = Resolver()
    planned, unresolved, changed = [], [], {}
    for path in sources():
        with open(os.path.join(ROOT, path), encoding="utf-8") as f:
            text = f.read()
        if OLD not in text:
            continue
        cits = citations(path, text, resolver)
        planned += [c for c in cits if c.new]
        unresolved += [c for c in cits if not c.new]
        edits = sorted((c for c in cits if c.new), key=lambda c: c.start, reverse=True)
        for c in edits:
            text = text[: c.start] + c.new + text[c.end :]
        if edits:
            changed[path] = text
    for c in planned:
        old, new = c.shown or (c.old, c.new)
        print(f"{c.path}:{c.line}: [{c.how}]\n    old: {_show(old)}\n    new: {_show(new)}")
    print()
    for c in unresolved:
        print(f"UNRESOLVED {c.path}:{c.line}: {c.problem}\n    {_show(c.old)}")
    files = {c.path for c in planned + unresolved}
    kinds = Counter(c.how.split(" of ")[0] for c in planned)
    problems = Counter(c.problem.split(":")[0] for c in unresolved)
    print(
        f"\n{len(planned) + len(unresolved)} citations of {OLD} in {len(files)} files: {len(planned)} rewritten in "
        f"{len({c.path for c in planned})} files ({', '.join(f'{n} by {k}' for k, n in kinds.most_common())}), "
        f"{len(unresolved)} left ({', '.join(f'{n} {k}' for k, n in problems.most_common())})."
    )
    if args.dry_run:
        print("dry run: nothing written")
        return 0
    for path, text in changed.items():
        with open(os.path.join(ROOT, path), "w", encoding="utf-8") as f:
            f.write(text)
    print(f"wrote {len(changed)} files; now `ruff format` the Python ones and `make figures`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
