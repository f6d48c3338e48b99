import os

import pytest
import torch

torch.set_num_threads(1)
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True, scope="session")
def _evaluation_cache_in_a_temporary_folder(tmp_path_factory):
    """The suite never writes into the user's cache (shadowrl.report.confirmation.CACHE_ENV); notebooks it runs inherit this."""
    os.environ["SHADOWRL_CACHE_DIR"] = str(tmp_path_factory.mktemp("shadowrl_cache"))


@pytest.fixture
def open_scenario():
    """No obstacle, agent far from the goal."""
    return {"agent": (1.0, 1.0), "goal": (8.0, 2.0), "obstacle": None}


@pytest.fixture
def blocked_scenario():
    """A vertical wall between agent and goal: the go-to-goal baseline gets stuck."""
    return {"agent": (2.0, 5.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))}
