import os

import pytest
import torch

torch.set_num_threads(1)
os.environ.setdefault("MPLBACKEND", "Agg")


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The suite reads the shipped evaluations of saved models and never adds to them (shadowrl.report.models);
# notebooks it runs inherit this.
os.environ["SHADOWRL_READONLY_DATA"] = os.path.join(ROOT, "data")


@pytest.fixture
def open_scenario():
    """No obstacle, agent far from the goal."""
    return {"agent": (1.0, 1.0), "goal": (8.0, 2.0), "obstacle": None}


@pytest.fixture
def blocked_scenario():
    """A vertical wall between agent and goal: the go-to-goal baseline gets stuck."""
    return {"agent": (2.0, 5.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))}
