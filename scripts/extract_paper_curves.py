"""Extract the paper's curves (Figs. 2-4) and the Fig. 5 heatmap image from its PDF.

Feeds data/paper/, the input of every paper column in REPRODUCTION.md and the figures.

    python scripts/extract_paper_curves.py [--pdf ../shared/paper/shadow-mode-paper.pdf]

Writes ``data/paper/curves.csv`` (figure, panel, curve, step, mean, error; curve = the legend
label), ``data/paper/axes.json`` (every axis map with its tick pairs and residual, and the PDF's
SHA-256) and ``data/paper/fig5_heatmap.png`` (inputs, apart from the generated ``figures/``). Needs PyMuPDF (in the ``test`` extra). The
method is in ``scripts/paper_pdf.py``; ``tests/test_paper.py`` checks it against the rendered page.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scripts import paper_pdf  # noqa: E402
from shadowrl.report import paper  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pdf", default=None, help=f"the paper's PDF (default: ${paper.PAPER_PDF_ENV} or {paper.DEFAULT_PDF} beside the repo)")
    parser.add_argument("--data-dir", default=os.path.join(ROOT, "data"))
    args = parser.parse_args(argv)
    pdf = paper.pdf_path(args.pdf)
    if not os.path.exists(pdf):
        parser.error(f"--pdf: no such file {pdf}")
    curves, maps = paper_pdf.extract_curves(pdf)
    out = os.path.join(args.data_dir, paper.CURVES_CSV)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    curves.to_csv(out, index=False, lineterminator="\n")
    with open(pdf, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    axes = {
        "pdf": os.path.basename(pdf),
        "pdf_sha256": sha,
        "axes": {k: {"slope": m.slope, "offset": m.offset, "residual": m.residual, "ticks": m.ticks} for k, m in sorted(maps.items())},
    }
    with open(os.path.join(os.path.dirname(out), "axes.json"), "w") as f:
        json.dump(axes, f, indent=1)
        f.write("\n")
    image = paper_pdf.extract_heatmap_image(os.path.join(args.data_dir, paper.FIG5_PNG), pdf)
    print(f"{len(curves)} points in {curves.groupby(['figure', 'panel', 'curve']).ngroups} curves -> {out}; Fig. 5 -> {image}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
