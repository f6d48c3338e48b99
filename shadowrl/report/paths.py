"""Where the repository keeps the report's inputs and outputs (an editable checkout: ``make venv``)."""

import os

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPO_FIGURES = os.path.join(REPO_ROOT, "figures")
"""Generated figures and tables of the shipped profile (outputs)."""
PAPER_INPUTS = os.path.join(REPO_ROOT, "data", "paper")
"""What was read off the paper's PDF (inputs): its curves, axis maps and the Fig. 5 image."""
