"""The shipped documents cannot go stale: regenerate every table from data/ and compare with the committed files.

This runs the main job as `make figures` does (every notebook through papermill, two side by side) into a
temporary folder, on the shipped profile, without training, once for the whole module, and checks that every table, REPRODUCTION.md
and the README's generated blocks come out as committed: text exactly, numbers within the tolerance stated
in tests/documents.py. A changed default that would mark runs stale fails here too (the main job refuses to train).
"""

import os

import pandas as pd
import pytest
from documents import assert_same_document, assert_same_table

from shadowrl.experiments import profiles
from shadowrl.notebooks import ROOT, regenerate
from shadowrl.report import readme

FIGURES = os.path.join(ROOT, "figures")


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("regen")
    code = regenerate(profile=profiles.SHIPPED_PROFILE, data_dir=os.path.join(ROOT, "data"), build_dir=str(out / "build"),
                      figures_dir=str(out / "figures"), train_missing=False, workers=2, timeout=900)
    assert code == 0, "the main job failed on the shipped results (see the log above)"
    return out


def _tables(folder) -> list[str]:
    return sorted(f for f in os.listdir(folder) if f.endswith((".csv", ".md", ".tex")))


def test_every_committed_table_regenerates(regenerated):
    committed_dir, fresh_dir = os.path.join(FIGURES, "tables"), regenerated / "figures" / "tables"
    committed, fresh = _tables(committed_dir), _tables(fresh_dir)
    assert committed == fresh, f"tables only committed: {sorted(set(committed) - set(fresh))}; only regenerated: {sorted(set(fresh) - set(committed))}"
    for name in committed:
        if name.endswith(".csv"):
            assert_same_table(pd.read_csv(fresh_dir / name), pd.read_csv(os.path.join(committed_dir, name)), name)
        else:
            assert_same_document((fresh_dir / name).read_text(), open(os.path.join(committed_dir, name)).read(), name)


def test_executed_notebooks_show_their_figures(regenerated):
    """A figure a notebook returns is stored as an image in the executed notebook, once: the inline backend is
    the kernel's (a module that switched matplotlib to Agg left "<Figure size ...>" text in its place)."""
    import nbformat

    executed = regenerated / "build" / profiles.SHIPPED_PROFILE
    for name in ("05_q_switch.ipynb", "07_training_regret.ipynb"):
        nb = nbformat.read(executed / name, as_version=4)
        outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
        images = [o for o in outputs if "image/png" in o.get("data", {})]
        texts = [o for o in outputs if "Figure size" in str(o.get("data", {}).get("text/plain", ""))
                 and "image/png" not in o.get("data", {})]
        assert images and not texts, (name, len(images), len(texts))


def test_reproduction_report_regenerates(regenerated):
    with open(os.path.join(ROOT, "REPRODUCTION.md")) as f:
        committed = f.read()
    assert_same_document((regenerated / "REPRODUCTION.md").read_text(), committed, "REPRODUCTION.md")


def test_readme_numbers_are_the_tables(regenerated):
    with open(readme.README) as f:
        committed = f.read()
    fresh = readme.render(committed, readme.blocks(str(regenerated / "figures" / "tables"), profiles.SHIPPED_PROFILE))
    assert_same_document(fresh, committed, "README.md's generated blocks")


def test_the_comparison_catches_a_changed_word_and_a_changed_number():
    assert_same_document("goal rate 0.545, 4 of 5 seeds", "goal rate 0.546, 4 of 5 seeds", "rounding")
    with pytest.raises(AssertionError, match="text changed"):
        assert_same_document("goal rate 0.55 (reproduced)", "goal rate 0.55 (partly)", "a verdict")
    with pytest.raises(AssertionError, match="a number changed"):
        assert_same_document("above π^b in 4 of 5 seeds", "above π^b in 5 of 5 seeds", "a count")
