"""The shipped documents cannot go stale: regenerate every table from data/ and compare with the committed files.

This runs the main job (`make figures`, every notebook through papermill) into a temporary folder,
on the shipped profile, without training, and checks that every table, REPRODUCTION.md and the
README's generated numbers come out exactly as committed. A changed default that would mark runs
stale fails here too (the main job refuses to train).
"""

import filecmp
import os

import pytest

from shadowrl.report import readme
from shadowrl.experiments import profiles
from shadowrl.notebooks import ROOT, regenerate

FIGURES = os.path.join(ROOT, "figures")


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("regen")
    code = regenerate(profile=profiles.SHIPPED_PROFILE, data_dir=os.path.join(ROOT, "data"), build_dir=str(out / "build"),
                      figures_dir=str(out / "figures"), train_missing=False, workers=1, timeout=900)
    assert code == 0, "the main job failed on the shipped results (see the log above)"
    return out


def test_every_committed_table_regenerates_identically(regenerated):
    committed = sorted(f for f in os.listdir(os.path.join(FIGURES, "tables")) if f.endswith((".csv", ".md", ".tex")))
    fresh = sorted(os.listdir(regenerated / "figures" / "tables"))
    assert committed == fresh, f"tables only committed: {sorted(set(committed) - set(fresh))}; only regenerated: {sorted(set(fresh) - set(committed))}"
    match, mismatch, errors = filecmp.cmpfiles(os.path.join(FIGURES, "tables"), regenerated / "figures" / "tables", committed, shallow=False)
    assert not mismatch and not errors, f"stale tables (rerun `make figures` and commit): {mismatch + errors}"


def test_reproduction_report_regenerates_identically(regenerated):
    with open(os.path.join(ROOT, "REPRODUCTION.md")) as f:
        committed = f.read()
    fresh = (regenerated / "REPRODUCTION.md").read_text()
    assert committed == fresh, "REPRODUCTION.md is stale: rerun `make figures` and commit"


def test_readme_numbers_are_the_tables(regenerated):
    with open(readme.README) as f:
        committed = f.read()
    assert readme.render(committed, readme.blocks(str(regenerated / "figures" / "tables"), profiles.SHIPPED_PROFILE)) == committed, \
        "README's generated blocks are stale: rerun `make figures` and commit"
