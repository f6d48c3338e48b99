"""The held-out check's model evaluation (shadowrl.report.confirmation), at the smoke budget."""

from __future__ import annotations

import pandas as pd
import pytest

from shadowrl.report import confirmation
from shadowrl.experiments.sweep import sweep


@pytest.fixture(scope="module")
def smoke_q_model(tmp_path_factory):
    data = str(tmp_path_factory.mktemp("data"))
    assert sweep("smoke", [confirmation.EXPERIMENT], workers=1, data_dir=data).ok
    return data


def test_evaluations_are_cached_by_content(smoke_q_model, tmp_path, monkeypatch):
    monkeypatch.setenv(confirmation.CACHE_ENV, str(tmp_path / "cache"))
    first = confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000)
    assert list(first.seed) == [0] and 0 <= first.goal_rate.iloc[0] <= 1 and 0 <= first.agent_share.iloc[0] <= 1
    assert len(list((tmp_path / "cache" / "evaluate_models").glob("*.csv"))) == 1

    def no_evaluation(*args, **kwargs):
        raise AssertionError("evaluated again although the result is cached")

    monkeypatch.setattr(confirmation, "_evaluate_models", no_evaluation)
    pd.testing.assert_frame_equal(confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000), first)
    with pytest.raises(AssertionError, match="evaluated again"):  # another test set is another key
        confirmation.evaluate_models("smoke", [0], smoke_q_model, 1_000_000)
    with pytest.raises(AssertionError, match="evaluated again"):  # so is another margin
        confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000, margin=5.0)


def test_the_cache_can_be_turned_off_and_is_deterministic(smoke_q_model, monkeypatch):
    monkeypatch.setenv(confirmation.CACHE_ENV, "")
    a = confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000, margin=5.0)
    b = confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000, margin=5.0)
    assert a.margin.iloc[0] == 5.0
    pd.testing.assert_frame_equal(a, b)
