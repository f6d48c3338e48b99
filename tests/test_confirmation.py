"""Evaluations of saved models are data: stored next to the model, keyed by what they depend on (shadowrl.report.models)."""

from __future__ import annotations

import os
import shutil

import pandas as pd
import pytest

from shadowrl.experiments.sweep import sweep
from shadowrl.report import confirmation, models


@pytest.fixture(scope="module")
def smoke_q_model(tmp_path_factory):
    data = str(tmp_path_factory.mktemp("data"))
    assert sweep("smoke", [confirmation.EXPERIMENT], workers=1, data_dir=data).ok
    return data


def _stored(data: str) -> str:
    return os.path.join(data, "smoke", confirmation.EXPERIMENT, "seed_0", models.EVALUATIONS_DIR, "combined_policy.csv")


def test_an_evaluation_is_stored_once_beside_its_model_and_read_back(smoke_q_model, monkeypatch):
    first = confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000)
    assert list(first.seed) == [0] and 0 <= first.goal_rate.iloc[0] <= 1 and 0 <= first.agent_share.iloc[0] <= 1
    stored = pd.read_csv(_stored(smoke_q_model), dtype={"key": str})
    assert len(stored) == 1 and stored.test_seed_offset.iloc[0] == 2_000_000 and len(stored.model_sha256.iloc[0]) == 64

    def no_evaluation(*args, **kwargs):
        raise AssertionError("evaluated again although the result is stored")

    monkeypatch.setattr(confirmation, "_evaluate_model", no_evaluation)
    pd.testing.assert_frame_equal(confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000), first)
    with pytest.raises(AssertionError, match="evaluated again"):  # another test set is another key
        confirmation.evaluate_models("smoke", [0], smoke_q_model, 1_000_000)
    with pytest.raises(AssertionError, match="evaluated again"):  # so is another margin
        confirmation.evaluate_models("smoke", [0], smoke_q_model, 2_000_000, margin=5.0)


def test_a_fresh_evaluation_gives_the_stored_numbers_and_a_read_only_folder_is_left_alone(smoke_q_model, tmp_path, monkeypatch):
    copy = str(tmp_path / "data")
    shutil.copytree(smoke_q_model, copy)
    a = confirmation.evaluate_models("smoke", [0], copy, 2_000_000, margin=5.0)
    assert a.margin.iloc[0] == 5.0
    before = open(_stored(copy)).read()
    os.remove(_stored(copy))
    monkeypatch.setenv(models.READ_ONLY_ENV, copy)
    with pytest.warns(UserWarning, match="computed here and not stored"):
        b = confirmation.evaluate_models("smoke", [0], copy, 2_000_000, margin=5.0)
    pd.testing.assert_frame_equal(a, b)  # the same machine and one thread: the same numbers
    assert not os.path.exists(_stored(copy)) and before
