"""The paper's own numbers: curves read exactly from the vector graphics of its PDF (Figs. 2-4).

``scripts/extract_paper_curves.py`` runs the extraction once (``scripts/paper_pdf.py``: the method, with PyMuPDF) and
writes ``data/paper/``; the package reads those files: :func:`load_curves`, :func:`paper_value`, :func:`fig5_image`.
"""

from __future__ import annotations

import os
from typing import Optional

import numpy as np
import pandas as pd

CURVES_CSV = os.path.join("paper", "curves.csv")
"""Relative to the data directory."""
CURVE_COLUMNS = ("figure", "panel", "curve", "step", "mean", "error")
PANELS = {"reward": "return", "goal-reaching rate": "goal_rate"}
"""The paper's y-axis label -> our metric name (its "reward" is the test return)."""
PAPER_PDF_ENV = "SHADOWRL_PAPER_PDF"
DEFAULT_PDF = os.path.join("..", "shared", "paper", "shadow-mode-paper.pdf")

# Which paper curve is which of our (experiment, policy); the paper never plots pi^b.
CURVE_MAP: dict[tuple[str, str], tuple[str, str]] = {
    ("fig2", "sparse, ε = 0.02"): ("agent_only_sparse_eps002", "agent"),
    ("fig2", "sparse, ε = 0.2"): ("agent_only_sparse_eps02", "agent"),
    ("fig2", "dense, ε = 0.02"): ("agent_only_dense_eps002", "agent"),
    ("fig2", "dense, ε = 0.2"): ("agent_only_dense_eps02", "agent"),
    ("fig3", "π^c, ε = 0.2, dense"): ("agent_decision_dense_eps02", "combined"),
    ("fig3", "π^c_reg, ε = 0.02, sparse"): ("agent_decision_sparse_eps002_lam2", "combined"),
    ("fig3", "π^a, ε = 0.2, dense"): ("agent_only_dense_eps02", "agent"),
    ("fig4", "π^a, ε = 0.02, sparse"): ("agent_only_sparse_eps002", "agent"),
    ("fig4", "π^c, ε = 0.02, sparse"): ("q_switch_plain_sparse_eps002", "combined"),
}
"""(figure, legend label) -> (our experiment, policy). Fig. 4's pi^c is the paper's plain Q rule."""


def pdf_path(path: Optional[str] = None) -> str:
    """The paper's PDF: ``path``, else ``$SHADOWRL_PAPER_PDF``, else ``../shared/paper/`` beside the repo."""
    if path:
        return path
    if os.environ.get(PAPER_PDF_ENV):
        return os.environ[PAPER_PDF_ENV]
    from shadowrl.report.paths import REPO_ROOT

    return os.path.normpath(os.path.join(REPO_ROOT, DEFAULT_PDF))


# ---------------------------------------------------------------------------- reading
FIG5_PNG = os.path.join("paper", "fig5_heatmap.png")
"""The paper's Fig. 5, an input: relative to the data directory, beside the curves read off the same PDF."""


def fig5_image(data_dir: str = "data") -> str:
    """The paper's Fig. 5 as a PNG, ``data/paper/fig5_heatmap.png``; where it is missing, ``FileNotFoundError`` says
    how to restore it or render it again from the PDF."""
    from shadowrl.report.paths import PAPER_INPUTS

    path = os.path.join(data_dir, FIG5_PNG)
    for candidate in (path, os.path.join(os.path.dirname(PAPER_INPUTS), FIG5_PNG)):  # a results folder of its own reads the repository's input
        if os.path.exists(candidate):
            return candidate
    raise FileNotFoundError(
        f"the paper's Fig. 5 is an input, {path}, shipped in the repository: restore it with "
        f"`git checkout -- {os.path.join('data', FIG5_PNG)}`, or render it from the PDF with `python scripts/extract_paper_curves.py`."
    )


def load_curves(data_dir: str = "data") -> pd.DataFrame:
    """The extracted curves (``data/paper/curves.csv``) with our ``experiment`` and ``policy`` added."""
    path = os.path.join(data_dir, CURVES_CSV)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path} is missing; run: python scripts/extract_paper_curves.py")
    df = pd.read_csv(path)
    missing = set(CURVE_COLUMNS) - set(df.columns)
    if missing:
        raise ValueError(f"{path}: missing columns {sorted(missing)}")
    mapped = [CURVE_MAP.get((f, c), (None, None)) for f, c in zip(df["figure"], df["curve"])]
    df["experiment"] = [m[0] for m in mapped]
    df["policy"] = [m[1] for m in mapped]
    return df


def paper_value(curves: pd.DataFrame, experiment: str, policy: str, metric: str, step: Optional[int] = None) -> tuple[float, float, int]:
    """``(mean, error, step)`` of the paper's curve for our (experiment, policy, metric).

    ``step=None`` gives its last evaluation; otherwise the evaluation nearest ``step`` (ties: the
    earlier). Where several figures plot the same curve, the first figure's is used. NaNs if the
    paper has no such curve.
    """
    sel = curves[(curves["experiment"] == experiment) & (curves["policy"] == policy) & (curves["panel"] == metric)]
    if sel.empty:
        return float("nan"), float("nan"), -1
    sel = sel[sel["figure"] == sorted(sel["figure"])[0]]
    if step is None:
        row = sel.loc[sel["step"].idxmax()]
    else:
        row = sel.iloc[int(np.argmin(np.abs(sel["step"].to_numpy() - step)))]
    return float(row["mean"]), float(row["error"]), int(row["step"])
