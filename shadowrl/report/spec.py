"""A study declared once: its tables' columns, its template and what fills it; :func:`write_study` writes it.

A table column says two things in one place: how a group of per-seed rows becomes the numeric cells the CSV keeps
(for the code that reads the table back), and how a reader sees them in the Markdown and LaTeX ("k of n", "mean ± std",
fixed digits). Declaring both together is what lets a study drop its hand-written table builder and renderer.
docs/architecture.md shows one study (``shadowrl.report.own_system``) as the example.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional, Union

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import template
from shadowrl.report.study import waiting

Rows = pd.DataFrame
"""One study's per-seed rows of one group (an arm, a variant and experiment, a seed set)."""


@dataclass(frozen=True)
class Value:
    """One cell per group: a number or a text; ``digits`` shows a number at fixed digits."""

    name: str
    of: Callable[[Rows], Any]
    digits: Optional[int] = None
    spec: str = ""
    """A format spec where fixed digits do not say it (``.1%``: a share as a percentage)."""
    shown: Optional[Callable[[pd.Series], str]] = None
    """How the cell reads where it reads other cells of its row too (the numbers' row in, "k of n (how)" out)."""

    def cells(self, g: Rows) -> dict[str, Any]:
        return {self.name: self.of(g)}


@dataclass(frozen=True)
class Spread:
    """The mean over seeds of ``column`` and its population std (two cells, "X" and "X std"), shown "mean ± std"."""

    name: str
    column: str
    digits: int = 2

    def cells(self, g: Rows) -> dict[str, Any]:
        return analysis.spread_cells(self.name, g[self.column])


@dataclass(frozen=True)
class Count:
    """How many seeds pass ``k``, out of ``n`` (two cells, "X" and "X of"), shown "k of n"."""

    name: str
    k: Callable[[Rows], int]
    n: Callable[[Rows], int] = len

    def cells(self, g: Rows) -> dict[str, Any]:
        return analysis.count_cells(self.name, self.k(g), self.n(g))


@dataclass(frozen=True)
class PerSeed:
    """Each seed's value of ``column`` in seed order, one text cell."""

    column: str
    spec: str = ".2f"
    name: str = "per seed"

    def cells(self, g: Rows) -> dict[str, Any]:
        return {self.name: ", ".join(f"{v:{self.spec}}" for v in g.sort_values("seed")[self.column])}


@dataclass(frozen=True)
class Beside:
    """Two numbers, ours and another's (π^b's), kept as their two cells and shown as one "ours (theirs)" cell named
    ``name``, in ours's place, both formatted by ``spec``."""

    name: str
    ours: Value
    theirs: Value
    spec: str = ""

    def cells(self, g: Rows) -> dict[str, Any]:
        return {**self.ours.cells(g), **self.theirs.cells(g)}


Column = Union[Value, Spread, Count, PerSeed, Beside]


@dataclass(frozen=True)
class Table:
    """A table of one row per group: the group's keys first, then each column's cells. ``counted``: keys given as count
    cells (:func:`shadowrl.report.analysis.count_cells`, such as the seeds done of those planned), shown "k of n"."""

    name: str
    caption: str
    columns: tuple[Column, ...]
    counted: tuple[str, ...] = ()
    hidden: tuple[str, ...] = ()
    """Cells the CSV keeps for its readers that the table as read shows only through another column's ``shown``."""
    labels: tuple[tuple[str, str], ...] = ()
    """``(CSV name, name as read)`` of the columns whose cell as read says more than its CSV name (with ``shown``)."""

    def row(self, keys: dict[str, Any], g: Rows) -> dict[str, Any]:
        out = dict(keys)
        for column in self.columns:
            out.update(column.cells(g))
        return out

    def numbers(self, groups: Iterable[tuple[dict[str, Any], Rows]]) -> pd.DataFrame:
        """The numeric table (the CSV): one :meth:`row` per ``(keys, rows)`` group."""
        return pd.DataFrame([self.row(keys, g) for keys, g in groups])

    def render(self, numbers: pd.DataFrame) -> pd.DataFrame:
        """The table as read: counts as "k of n", fixed digits, spreads as "mean ± std" (one seed: its value alone), two
        numbers side by side as "ours (theirs)"."""
        spreads = {c.name: c.digits for c in self.columns if isinstance(c, Spread)}
        counts = [*self.counted, *(c.name for c in self.columns if isinstance(c, Count))]
        fixed = {c.name: c.digits for c in self.columns if isinstance(c, Value) and c.digits is not None}
        shown = analysis.render_numbers(numbers, spreads, counts, fixed)
        if numbers.empty:
            return shown
        for column in self.columns:
            if isinstance(column, Value) and column.spec:
                shown[column.name] = numbers[column.name].map(f"{{:{column.spec}}}".format)
            if isinstance(column, Value) and column.shown:
                shown[column.name] = [column.shown(row) for _, row in numbers.iterrows()]
        beside = {c.name: (c.ours.name, c.theirs.name, c.spec) for c in self.columns if isinstance(c, Beside)}
        return analysis.render_beside(shown, beside).drop(columns=list(self.hidden)).rename(columns=dict(self.labels))

    def write(self, numbers: pd.DataFrame, figures_dir: str) -> pd.DataFrame:
        """CSV, Markdown and LaTeX under ``figures_dir``'s tables; returns the table as read."""
        analysis.write_table(numbers, self.name, tables_dir(figures_dir), caption=self.caption, render=self.render)
        return self.render(numbers)


@dataclass(frozen=True)
class Study:
    """A study: the profiles whose runs it reads, its template (``templates/NAME.md``, a title line first) and ``fill``,
    which writes its tables and figures and returns the template's values. Until its runs are in, the study is its
    title and one progress line per profile; with ``partial``, until its first run is in (its rule reads seeds as they land).

    A module's ``STUDY`` with a ``document`` is found by :func:`declared`: ``make figures`` writes it as
    ``reproduction/DOCUMENT.md`` and lists it in REPRODUCTION.md's contents as ``link``, after the study ``after``."""

    name: str
    profiles: tuple[str, ...]
    fill: Callable[..., dict[str, str]]
    tables: tuple[Table, ...] = field(default=())
    partial: bool = False
    shipped_only: bool = False
    """Judged on the shipped profile's runs alone: another profile's report says so in one line."""
    document: str = ""
    link: str = ""
    after: str = ""

    @property
    def template(self) -> str:
        return template(self.name)


def declared() -> list[Study]:
    """Every report module's ``STUDY`` that names its ``document``, in module order: a new study needs its module, its
    template and its notebook, and no line elsewhere."""
    import importlib
    import pkgutil

    import shadowrl.report as package

    found = (getattr(importlib.import_module(f"{package.__name__}.{m.name}"), "STUDY", None) for m in pkgutil.iter_modules(package.__path__))
    return [study for study in found if isinstance(study, Study) and study.document]


def write_study(study: Study, data_dir: str, figures_dir: str, **context: Any) -> str:
    """The study's text, its tables and figures written on the way (``context``: what other studies computed)."""
    template = study.template
    if study.shipped_only and getattr(context.get("prof"), "name", None) != profiles.SHIPPED_PROFILE:
        return template.split("\n", 1)[0] + "\n\nJudged on the shipped profile only.\n"
    if wait := waiting(data_dir, *study.profiles, some=study.partial):
        return template.split("\n", 1)[0] + "\n\n" + wait + "\n"
    return template.format(**study.fill(data_dir, figures_dir, **context))


__all__ = ["Beside", "Count", "PerSeed", "Spread", "Study", "Table", "Value", "declared", "write_study"]
