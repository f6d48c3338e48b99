"""Where the repository keeps the report's inputs and outputs (an editable checkout: ``make venv``)."""

import os

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPO_FIGURES = os.path.join(REPO_ROOT, "figures")
"""Generated figures and tables of the shipped profile (outputs)."""
PAPER_INPUTS = os.path.join(REPO_ROOT, "data", "paper")
"""What was read off the paper's PDF (inputs): its curves, axis maps and the Fig. 5 image."""


def template(name: str) -> str:
    """The Markdown of a generated document's fixed text, ``templates/NAME.md``, with ``str.format`` fields for its
    numbers: the prose is edited as Markdown, the numbers come from the code."""
    from importlib.resources import files

    return (files("shadowrl.report") / "templates" / f"{name}.md").read_text(encoding="utf-8")


def sentences(name: str) -> dict[str, str]:
    """A template of one sentence per line, each after its key and ": " (``templates/NAME.md``): the sentences a rule
    picks from by its outcome (a verdict, a chosen class)."""
    return dict(line.split(": ", 1) for line in template(name).splitlines())
