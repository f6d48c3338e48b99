"""The paper's curves read exactly from the vector graphics of its PDF (Figs. 2-4), and its Fig. 5 as an image.

The figures are pgfplots output, so every mean is a vertex of a stroked polyline and every error
bar a vertical stroke, in page coordinates. :func:`extract_curves` maps them to data through the
axis ticks: each tick label is matched to its tick mark, and a least-squares line through the
(page position, label value) pairs gives the axis map, whose residual is kept as a check. Legend
entries are matched to curves by the colour of the sample line drawn left of each entry.

It runs once, from ``scripts/extract_paper_curves.py``, which writes ``data/paper/``; the package reads those files
(:mod:`shadowrl.report.paper`) and needs neither this module nor PyMuPDF. ``tests/test_paper.py`` checks it against
the rendered page.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import pandas as pd

from shadowrl.report.paper import CURVE_COLUMNS, PANELS, pdf_path


@dataclass(frozen=True)
class AxisMap:
    """``value = slope * page_coordinate + offset``, fitted through the tick marks."""

    slope: float
    offset: float
    residual: float
    """Largest |fit - label| over the ticks, in data units: ~0 when labels and marks agree."""
    ticks: tuple[tuple[float, float], ...]
    """(page coordinate of the tick mark, label value) pairs used in the fit."""

    def __call__(self, coord: Any) -> Any:
        return self.slope * np.asarray(coord, dtype=float) + self.offset


def _number(text: str) -> Optional[float]:
    text = text.replace("−", "-").replace(" ", "")
    return float(text) if re.fullmatch(r"-?\d+(\.\d+)?", text) else None


def _lines(page: Any) -> list[dict[str, Any]]:
    """Horizontal text lines: joined text, bbox, spans."""
    out = []
    for block in page.get_text("dict")["blocks"]:
        for line in block.get("lines", []):
            if any(s["text"].strip() for s in line["spans"]):
                out.append(
                    {"text": "".join(s["text"] for s in line["spans"]).strip(), "bbox": line["bbox"], "dir": line["dir"], "spans": line["spans"]}
                )
    return out


def _fit(pairs: list[tuple[float, float]], what: str) -> AxisMap:
    if len(pairs) < 2:
        raise ValueError(f"{what}: fewer than two tick labels matched to tick marks")
    coords, values = np.array(pairs).T
    slope, offset = np.polyfit(coords, values, 1)
    residual = float(np.max(np.abs(slope * coords + offset - values)))
    return AxisMap(float(slope), float(offset), residual, tuple((float(c), float(v)) for c, v in pairs))


def _segments(drawing: dict[str, Any]) -> list[tuple[float, float, float, float]]:
    return [(it[1].x, it[1].y, it[2].x, it[2].y) for it in drawing["items"] if it[0] == "l"]


def _axis_maps(frame: Any, drawings: list[dict], lines: list[dict]) -> tuple[AxisMap, AxisMap]:
    """x and y maps of one axis frame from its tick marks (grey strokes) and tick labels."""
    x_marks, y_marks = set(), set()
    for d in drawings:
        if d.get("color") is None or not np.allclose(d["color"], 0.5, atol=0.01) or not frame.contains(d["rect"]):
            continue
        for x0, y0, x1, y1 in _segments(d):
            if abs(x0 - x1) < 1e-6 and abs(y0 - y1) < 5:
                x_marks.add(round(x0, 3))
            elif abs(y0 - y1) < 1e-6 and abs(x0 - x1) < 5:
                y_marks.add(round(y0, 3))
    x_labels, y_labels, factor = [], [], 1.0
    for line in lines:
        if line["dir"] != (1.0, 0.0):
            continue
        x0, y0, x1, y1 = line["bbox"]
        value = _number(line["text"])
        if frame.y1 < y0 < frame.y1 + 9 and frame.x0 - 6 < x0 and x1 < frame.x1 + 6 and value is not None:
            x_labels.append(((x0 + x1) / 2, value))
        elif frame.x0 - 22 < x0 and x1 < frame.x0 + 1 and frame.y0 - 6 < y0 and y1 < frame.y1 + 6 and value is not None:
            y_labels.append(((y0 + y1) / 2, value))
        elif frame.y1 + 8 < y0 < frame.y1 + 18 and "·10" in line["text"].replace(" ", ""):
            exponent = _number(line["spans"][-1]["text"])
            if exponent is not None:
                factor = 10.0**exponent
    if not x_marks or not y_marks:
        raise ValueError(f"axis frame at {tuple(round(v, 1) for v in frame)}: no tick marks found")
    xm, ym = np.array(sorted(x_marks)), np.array(sorted(y_marks))
    x_pairs = [(float(xm[np.argmin(abs(xm - c))]), v * factor) for c, v in x_labels]
    y_pairs = [(float(ym[np.argmin(abs(ym - c))]), v) for c, v in y_labels]
    return _fit(x_pairs, "x axis"), _fit(y_pairs, "y axis")


def _legend(page: Any, drawings: list[dict], lines: list[dict], frames: list[Any]) -> dict[tuple, str]:
    """Colour -> legend label, from the short sample strokes beside the legend entries."""
    right = max(f.x1 for f in frames)
    top, bottom = min(f.y0 for f in frames) - 10, max(f.y1 for f in frames) + 10
    samples = []
    for d in drawings:
        r, color = d["rect"], d.get("color")
        if color is None or r.x0 < right or r.width < 3 or r.width > 20 or r.height > 3 or not top < r.y0 < bottom:
            continue
        if np.allclose(color, color[0], atol=0.01) and min(abs(color[0] - g) for g in (0.0, 0.5, 0.75)) < 0.01:  # black/grey: box, not a curve
            continue
        samples.append((tuple(round(c, 3) for c in color), (r.y0 + r.y1) / 2, r.x1))
    spans = [s for line in lines for s in line["spans"] if s["bbox"][0] > right and line["dir"] == (1.0, 0.0) and top < s["bbox"][1] < bottom]
    legend: dict[tuple, str] = {}
    for color, yc, x_end in samples:
        if color in legend:
            continue
        row = [s for s in spans if s["bbox"][0] >= x_end - 1 and s["bbox"][0] < x_end + 60 and abs((s["bbox"][1] + s["bbox"][3]) / 2 - yc) < 3.2]
        if not row:
            continue
        main = max(s["size"] for s in row)
        base = np.mean([(s["bbox"][1] + s["bbox"][3]) / 2 for s in row if s["size"] == main and s["text"].strip()])
        parts = []
        for s in row:
            cy = (s["bbox"][1] + s["bbox"][3]) / 2
            kind = 0 if s["size"] == main else (1 if cy < base else 2)
            parts.append((round(s["bbox"][0]), kind, s["text"]))
        text = "".join(("^" if k == 1 else "_" if k == 2 else "") + t for _, k, t in sorted(parts))
        legend[color] = re.sub(r"\s+", " ", text.replace("ϵ", "ε")).strip()
    return legend


def extract_curves(path: Optional[str] = None) -> tuple[pd.DataFrame, dict[str, AxisMap]]:
    """Every curve of the PDF's line plots as rows ``figure, panel, curve, step, mean, error``.

    Also returns the axis maps, keyed ``"figN/panel/x"`` and ``"figN/panel/y"``, for checking.
    """
    import pymupdf  # only needed here

    doc = pymupdf.open(pdf_path(path))
    rows, maps = [], {}
    for page in doc:
        drawings = page.get_drawings()
        frames = [
            d["rect"]
            for d in drawings
            if d.get("color") is not None
            and np.allclose(d["color"], 0)
            and d["rect"].width > 50
            and d["rect"].height > 50
            and len(d["items"]) == 1
            and d["items"][0][0] in ("re", "qu")
        ]
        if not frames:
            continue
        lines = _lines(page)
        captions = sorted((line["bbox"][1], int(m.group(1))) for line in lines if (m := re.match(r"Figure (\d+):", line["text"])))
        legends: dict[int, dict[tuple, str]] = {}
        for frame in frames:
            fig = next((n for y, n in captions if y > frame.y1), None)
            if fig is None:
                continue
            same = [f for f in frames if next((n for y, n in captions if y > f.y1), None) == fig]
            if fig not in legends:
                legends[fig] = _legend(page, drawings, lines, same)
            ylabel = next(
                (
                    line["text"]
                    for line in lines
                    if line["dir"] == (0.0, -1.0) and frame.x0 - 25 < line["bbox"][0] < frame.x0 and frame.y0 < line["bbox"][1] < frame.y1
                ),
                None,
            )
            panel = PANELS.get(ylabel or "", ylabel or "?")
            xmap, ymap = _axis_maps(frame, drawings, lines)
            maps[f"fig{fig}/{panel}/x"], maps[f"fig{fig}/{panel}/y"] = xmap, ymap
            inside = [
                d
                for d in drawings
                if d.get("color") is not None and frame.contains(d["rect"]) and tuple(round(c, 3) for c in d["color"]) in legends[fig]
            ]
            for d in inside:
                color = tuple(round(c, 3) for c in d["color"])
                segs = _segments(d)
                # The polyline of means spans the plot; single strokes are error-bar pieces, short closed paths marks.
                if len(segs) < 2 or d["rect"].width < 0.5 * frame.width:
                    continue
                xs = np.array([segs[0][0]] + [s[2] for s in segs])
                ys = np.array([segs[0][1]] + [s[3] for s in segs])
                bars = [
                    s
                    for e in inside
                    if tuple(round(c, 3) for c in e["color"]) == color and len(_segments(e)) == 1
                    for s in _segments(e)
                    if abs(s[0] - s[2]) < 1e-6
                ]
                for x, y in zip(xs, ys):
                    ends = [v for s in bars if abs(s[0] - x) < 0.05 for v in (s[1], s[3])]
                    half = (max(ends) - min(ends)) / 2 if ends else 0.0
                    rows.append(
                        {
                            "figure": f"fig{fig}",
                            "panel": panel,
                            "curve": legends[fig][color],
                            "step": int(round(float(xmap(x)) / 1000.0) * 1000),
                            "mean": float(ymap(y)),
                            "error": float(abs(ymap.slope) * half),
                        }
                    )
    if not rows:
        raise ValueError(f"no line plots found in {pdf_path(path)}")
    df = pd.DataFrame(rows, columns=list(CURVE_COLUMNS)).sort_values(["figure", "panel", "curve", "step"], kind="stable")
    # The axis maps are exact to ~1e-3 of a tick step; 4 decimals keep that and drop float noise (and -0.0).
    df[["mean", "error"]] = df[["mean", "error"]].round(4) + 0.0
    return df.reset_index(drop=True), maps


def extract_heatmap_image(out_path: str, path: Optional[str] = None, caption: str = "Figure 5:", dpi: int = 250) -> str:
    """Render the figure above ``caption`` (Fig. 5: vector heatmap and a raster colour bar) to a PNG.

    The figure region is the union of everything drawn between the previous text block and the
    caption, so axis labels and the colour bar come along.
    """
    import pymupdf

    doc = pymupdf.open(pdf_path(path))
    for page in doc:
        lines = _lines(page)
        cap = next((line for line in lines if line["text"].startswith(caption)), None)
        if cap is None:
            continue
        cap_top = cap["bbox"][1]
        rects = [d["rect"] for d in page.get_drawings() if d["rect"].y1 <= cap_top]
        rects += [pymupdf.Rect(info["bbox"]) for info in page.get_image_info() if info["bbox"][3] <= cap_top]
        rects += [
            pymupdf.Rect(line["bbox"])
            for line in lines
            if line["bbox"][3] <= cap_top and any(r.intersects(pymupdf.Rect(line["bbox"]) + (-15, -15, 15, 15)) for r in rects)
        ]
        if not rects:
            break
        clip = pymupdf.Rect(rects[0])
        for r in rects[1:]:
            clip |= r
        clip = clip + (-2, -2, 2, 2)
        os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
        page.get_pixmap(dpi=dpi, clip=clip).save(out_path)
        return out_path
    raise ValueError(f"no figure captioned {caption!r} in {pdf_path(path)}")
