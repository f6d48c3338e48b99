"""The study spec (issue 51): one declaration gives the CSV's numbers and the reader's table, and a declared study's
tables read back from the shipped CSVs render as the shipped Markdown."""

import os

import pandas as pd
import pytest

from shadowrl.report import do_no_harm, own_system
from shadowrl.report.spec import Count, PerSeed, Spread, Table, Value

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_a_column_declares_its_cells_and_how_they_read():
    table = Table(
        "toy",
        "",
        (
            Spread("return", "r", 1),
            PerSeed("r", ".0f"),
            Count("above π^b", lambda g: (g.r > g.b).sum()),
            Value("π^b", lambda g: g.b.mean(), 1),
        ),
        counted=("seeds",),
    )
    runs = pd.DataFrame({"seed": [2, 0, 1], "r": [3.0, 1.0, 2.0], "b": [1.5, 1.5, 1.5]})
    numbers = table.numbers([({"arm": "x", "seeds": 3, "seeds of": 5}, runs)])
    assert list(numbers.columns) == ["arm", "seeds", "seeds of", "return", "return std", "per seed", "above π^b", "above π^b of", "π^b"]
    shown = table.render(numbers).iloc[0].to_dict()
    assert shown == {"arm": "x", "seeds": "3 of 5", "return": "2.0 ± 0.8", "per seed": "1, 2, 3", "above π^b": "2 of 3", "π^b": "1.5"}


def test_a_cell_can_read_its_rows_other_cells_which_the_csv_keeps_and_the_reader_sees_through_it():
    table = Table(
        "toy",
        "",
        (
            Value("worse", lambda g: int((g.r < g.b).sum()), shown=lambda row: f"{row['worse']} of {row['compared']} ({row['by']})"),
            Value("compared", len),
            Value("by", lambda g: "means"),
        ),
        hidden=("compared", "by"),
    )
    numbers = table.numbers([({"arm": "x"}, pd.DataFrame({"r": [1.0, 3.0], "b": [2.0, 2.0]}))])
    assert list(numbers.columns) == ["arm", "worse", "compared", "by"]
    assert table.render(numbers).iloc[0].to_dict() == {"arm": "x", "worse": "1 of 2 (means)"}


def test_a_declared_studys_tables_render_from_their_shipped_numbers():
    for table in (*own_system.STUDY.tables, do_no_harm.TODAY):
        numbers = pd.read_csv(os.path.join(ROOT, "figures", "tables", f"{table.name}.csv"))
        with open(os.path.join(ROOT, "figures", "tables", f"{table.name}.md")) as f:
            assert table.render(numbers).to_markdown(index=False) in f.read()


def test_a_declared_study_is_found_and_listed_after_the_study_it_names():
    from shadowrl.report import document, spec

    declared = {study.document: study for study in spec.declared()}
    assert {"defaults", "earned_confirm"} <= set(declared)
    lines = document.contents(list(declared.values())).splitlines()
    links = [line.split("(reproduction/")[1].split(".md")[0] for line in lines]
    fixed = [name for name, _ in document.CONTENTS]
    assert [name for name in links if name not in declared] == fixed
    for study in declared.values():
        assert links.index(study.after) < links.index(study.document)
        following = fixed[fixed.index(study.after) + 1] if study.after in fixed[:-1] else None  # the next fixed file, if any
        assert following is None or links.index(study.document) < links.index(following)
    lost = spec.Study("lost", (), lambda *a, **k: {}, document="lost", link="x", after="no_such_study")
    with pytest.raises(ValueError, match="after='no_such_study'"):
        document.contents([lost])
