"""The paper's curves, extracted from its PDF: the tick mapping, and values against the rendered page."""

import os

import numpy as np
import pandas as pd
import pytest

from scripts import paper_pdf
from shadowrl.report import paper

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")


def _pdf_or_skip() -> str:
    pytest.importorskip("pymupdf")
    path = paper.pdf_path()
    if not os.path.exists(path):
        pytest.skip(f"the paper's PDF is not at {path} (set ${paper.PAPER_PDF_ENV})")
    return path


@pytest.fixture(scope="module")
def extracted():
    return paper_pdf.extract_curves(_pdf_or_skip())


def test_tick_mapping_is_exact(extracted):
    _, maps = extracted
    assert len(maps) == 12  # figs 2-4, two panels each, x and y
    for key, m in maps.items():
        values = [v for _, v in m.ticks]
        step = np.min(np.diff(sorted(values)))
        assert len(m.ticks) >= 5, key
        assert m.residual < 0.01 * step, (key, m.residual)  # labels and marks agree to 1 % of a tick step
    # pgfplots gives every panel the same x scale: 2e5 steps per 22.88 pt
    slopes = {round(m.slope) for k, m in maps.items() if k.endswith("/x")}
    assert max(slopes) - min(slopes) <= 1
    # y axes run upwards on the page: larger values sit higher (smaller page y)
    assert all(m.slope < 0 for k, m in maps.items() if k.endswith("/y"))


def test_committed_csv_is_the_extraction(extracted):
    df, _ = extracted
    shipped = pd.read_csv(os.path.join(DATA, paper.CURVES_CSV))
    pd.testing.assert_frame_equal(shipped.reset_index(drop=True), df.reset_index(drop=True), check_dtype=False, atol=1e-9)


def test_curves_grid_and_known_values(extracted):
    df, _ = extracted
    assert df.groupby(["figure", "panel", "curve"]).ngroups == 18
    assert sorted(df.step.unique()) == list(range(60_000, 780_001, 60_000))  # the paper's evaluation grid
    g = df.set_index(["figure", "panel", "curve", "step"])
    # Read off the rendered page (Fig. 3 goal rate, pi^c_reg): 0.33 at 6e4 and 0.70 at 1.2e5.
    assert g.loc[("fig3", "goal_rate", "π^c_reg, ε = 0.02, sparse", 60_000), "mean"] == pytest.approx(0.333, abs=0.005)
    assert g.loc[("fig3", "goal_rate", "π^c_reg, ε = 0.02, sparse", 120_000), "mean"] == pytest.approx(0.70, abs=0.005)
    # Fig. 2 sparse eps=0.02 sits flat on the -100 line (every episode times out), error bar 0.
    flat = df[(df.figure == "fig2") & (df.panel == "return") & (df.curve == "sparse, ε = 0.02") & (df.step <= 300_000)]
    assert np.allclose(flat["mean"], -100, atol=0.01) and np.allclose(flat["error"], 0, atol=0.01)
    # The same curve drawn twice (Fig. 2 dense eps=0.2 and Fig. 3's pi^a) is extracted identically.
    a = df[(df.figure == "fig2") & (df.curve == "dense, ε = 0.2")].sort_values(["panel", "step"])
    b = df[(df.figure == "fig3") & (df.curve == "π^a, ε = 0.2, dense")].sort_values(["panel", "step"])
    np.testing.assert_allclose(a["mean"], b["mean"], atol=0.01)


def test_values_land_on_the_rendered_curve(extracted):
    """Map extracted means back to the page, render it, and find the curve's colour there."""
    import pymupdf

    df, maps = extracted
    doc = pymupdf.open(_pdf_or_skip())
    checks = [
        ("fig3", "goal_rate", "π^c, ε = 0.2, dense", 420_000, 8),
        ("fig4", "return", "π^c, ε = 0.02, sparse", 240_000, 8),
        ("fig2", "goal_rate", "dense, ε = 0.2", 780_000, 7),
    ]
    for fig, panel, curve, step, page_no in checks:
        row = df[(df.figure == fig) & (df.panel == panel) & (df.curve == curve) & (df.step == step)].iloc[0]
        xm, ym = maps[f"{fig}/{panel}/x"], maps[f"{fig}/{panel}/y"]
        x, y = (step - xm.offset) / xm.slope, (row["mean"] - ym.offset) / ym.slope
        # the stroke that passes through (x, y): its colour is what the page must show there
        near = [
            (min(abs(p.x - x) + abs(p.y - y) for it in d["items"] if it[0] == "l" for p in it[1:3]), d["color"])
            for d in doc[page_no].get_drawings()
            if d.get("color") is not None and len(d["items"]) > 5
        ]
        gap, colour = min(near, key=lambda t: t[0])
        assert gap < 0.05, (fig, curve, step, gap)
        zoom = 8
        pix = doc[page_no].get_pixmap(matrix=pymupdf.Matrix(zoom, zoom), clip=pymupdf.Rect(x - 0.5, y - 0.5, x + 0.5, y + 0.5))
        img = np.frombuffer(pix.samples, dtype=np.uint8).reshape(pix.height, pix.width, pix.n)[..., :3].reshape(-1, 3).astype(float)
        dist = np.min(np.linalg.norm(img - np.array(colour) * 255, axis=1))
        assert dist < 40, (fig, panel, curve, step, dist)  # the rendered page shows that colour within 0.5 pt
        assert np.max(np.linalg.norm(img - 255, axis=1)) > 100, (fig, curve, step)  # and it is not blank paper


def test_paper_value_nearest_and_last():
    curves = pd.DataFrame(
        {
            "figure": "fig3",
            "panel": "goal_rate",
            "curve": "x",
            "step": [60_000, 120_000, 780_000],
            "mean": [0.3, 0.7, 0.8],
            "error": [0.1, 0.2, 0.05],
            "experiment": "e",
            "policy": "combined",
        }
    )
    assert paper.paper_value(curves, "e", "combined", "goal_rate", 100_000) == (0.7, 0.2, 120_000)
    assert paper.paper_value(curves, "e", "combined", "goal_rate", 50_000) == (0.3, 0.1, 60_000)
    assert paper.paper_value(curves, "e", "combined", "goal_rate") == (0.8, 0.05, 780_000)
    mean, err, step = paper.paper_value(curves, "other", "combined", "goal_rate", 100_000)
    assert np.isnan(mean) and step == -1


def test_every_curve_maps_to_an_experiment():
    df = paper.load_curves(DATA)
    assert df.experiment.notna().all(), df[df.experiment.isna()].curve.unique()
