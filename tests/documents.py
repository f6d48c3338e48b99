"""Compare generated documents: their text exactly, their numbers within a stated tolerance.

A number computed from the shipped files is the same on any machine up to float rounding in the last
digits (a mean summed in another order, libm); the evaluations of saved models are shipped as data
(shadowrl.report.models), so no near-tie of the critic is decided again here. :data:`RTOL` and
:data:`ATOL` cover the rounding, and a rounded 3-decimal figure that moves by one unit in its last place.
Words, counts' wording, column names and layout must match exactly.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

RTOL = 1e-3
ATOL = 1e-3
"""|fresh - committed| <= ATOL + RTOL * |committed| for every number (numpy.testing.assert_allclose)."""

NUMBER = re.compile(r"(?<![\w.])-?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w])")


def split_numbers(text: str) -> tuple[str, list[float]]:
    """The text with every number replaced by ``{n}``, and the numbers (thousands separators dropped)."""
    numbers = [float(m.group().replace(",", "")) for m in NUMBER.finditer(text)]
    return NUMBER.sub("{n}", text), numbers


def assert_same_document(fresh: str, committed: str, what: str) -> None:
    fresh_text, fresh_numbers = split_numbers(fresh)
    committed_text, committed_numbers = split_numbers(committed)
    assert fresh_text == committed_text, f"{what}: the text changed (rerun `make figures` and commit)"
    np.testing.assert_allclose(fresh_numbers, committed_numbers, rtol=RTOL, atol=ATOL, err_msg=f"{what}: a number changed")


def assert_same_table(fresh: pd.DataFrame, committed: pd.DataFrame, what: str) -> None:
    pd.testing.assert_frame_equal(fresh, committed, check_exact=False, rtol=RTOL, atol=ATOL, obj=what)
