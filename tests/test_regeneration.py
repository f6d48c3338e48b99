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
    code = regenerate(
        profile=profiles.SHIPPED_PROFILE,
        data_dir=os.path.join(ROOT, "data"),
        build_dir=str(out / "build"),
        figures_dir=str(out / "figures"),
        train_missing=False,
        workers=2,
        timeout=900,
    )
    assert code == 0, "the main job failed on the shipped results (see the log above)"
    return out


def _tables(folder) -> list[str]:
    return sorted(f for f in os.listdir(folder) if f.endswith((".csv", ".md", ".tex")))


def test_every_committed_table_regenerates(regenerated):
    committed_dir, fresh_dir = os.path.join(FIGURES, "tables"), regenerated / "figures" / "tables"
    committed, fresh = _tables(committed_dir), _tables(fresh_dir)
    assert committed == fresh, (
        f"tables only committed: {sorted(set(committed) - set(fresh))}; only regenerated: {sorted(set(fresh) - set(committed))}"
    )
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
        texts = [o for o in outputs if "Figure size" in str(o.get("data", {}).get("text/plain", "")) and "image/png" not in o.get("data", {})]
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
    with open(readme.USING) as f:
        committed = f.read()
    fresh = readme.render(committed, {"harm": readme.harm_block(str(regenerated / "figures" / "tables"))})
    assert_same_document(fresh, committed, "docs/using.md's generated block")


def test_every_study_file_regenerates(regenerated):
    """REPRODUCTION.md's studies, one generated file each under reproduction/ (issue 40)."""
    committed_dir, fresh_dir = os.path.join(ROOT, "reproduction"), regenerated / "reproduction"
    committed, fresh = sorted(os.listdir(committed_dir)), sorted(os.listdir(fresh_dir))
    assert committed == fresh and len(committed) >= 7, (committed, fresh)
    for name in committed:
        assert_same_document((fresh_dir / name).read_text(), open(os.path.join(committed_dir, name)).read(), f"reproduction/{name}")


def test_the_documents_put_the_findings_first():
    """The README is read in two minutes and REPRODUCTION.md opens with its summary (issue 40): sizes and order."""
    readme_text = open(readme.README).read()
    assert len(readme_text.encode()) <= 8_000
    first = "\n".join(readme_text.splitlines()[:60])
    for needed in (
        "<!-- BEGIN generated: verdict -->",
        "<!-- BEGIN generated: findings -->",
        "<!-- BEGIN generated: claims -->",
        "make figures",
        "make test",
        "![",
        "REPRODUCTION.md",
        "docs/using.md",
        "00_tutorial",
    ):
        assert needed in first, needed
    report = open(os.path.join(ROOT, "REPRODUCTION.md")).read()
    assert len(report.encode()) <= 30_000
    summary = report.split("<!-- BEGIN generated: summary -->", 1)[1].split("<!-- END generated: summary -->", 1)[0]
    assert 500 < len(summary.encode()) <= 3_000 and report.index("## Summary") < report.index("## The claims")


def test_the_comparison_catches_a_changed_word_and_a_changed_number():
    assert_same_document("goal rate 0.545, 4 of 5 seeds", "goal rate 0.546, 4 of 5 seeds", "rounding")
    with pytest.raises(AssertionError, match="text changed"):
        assert_same_document("goal rate 0.55 (reproduced)", "goal rate 0.55 (partly)", "a verdict")
    with pytest.raises(AssertionError, match="a number changed"):
        assert_same_document("above π^b in 4 of 5 seeds", "above π^b in 5 of 5 seeds", "a count")


def _outputs(nb) -> tuple[list[str], list[int]]:
    """Per code cell: its text outputs joined, and how many images it shows."""
    texts, images = [], []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        parts = []
        for o in cell.get("outputs", []):
            data = o.get("data", {})
            parts.append(
                str(o.get("text", "")) + str(data.get("text/markdown", "")) + ("" if "image/png" in data else str(data.get("text/plain", "")))
            )
        texts.append("".join(parts))
        images.append(sum("image/png" in o.get("data", {}) for o in cell.get("outputs", [])))
    return texts, images


def test_the_shipped_executed_notebooks_are_what_the_main_job_makes(regenerated):
    """notebooks/executed/ holds the main job's executed notebooks (issue 40): the same cells, the same text outputs
    (numbers within the stated tolerance) and the same figures, and nothing that changes from one run to the next."""
    from shadowrl.notebooks import EXECUTED_DIR, VOLATILE_METADATA, scrubbed

    shipped = sorted(os.listdir(EXECUTED_DIR))
    build = regenerated / "build" / profiles.SHIPPED_PROFILE
    assert shipped == sorted(p.name for p in build.glob("[0-9][0-9]_*.ipynb")) and len(shipped) == 11
    import nbformat

    for name in shipped:
        committed = nbformat.read(os.path.join(EXECUTED_DIR, name), as_version=4)
        fresh = scrubbed(str(build / name), {os.path.join(ROOT, "data"): "../data", str(regenerated / "figures"): "../figures"})
        assert [c.source for c in fresh.cells] == [c.source for c in committed.cells], name
        (fresh_text, fresh_images), (text, images) = _outputs(fresh), _outputs(committed)
        assert fresh_images == images and sum(images) + len("".join(text)) > 0, name
        assert_same_document("\n".join(fresh_text), "\n".join(text), f"notebooks/executed/{name}")
        assert not any(k in committed.metadata for k in VOLATILE_METADATA) and "/tmp" not in open(os.path.join(EXECUTED_DIR, name)).read()
