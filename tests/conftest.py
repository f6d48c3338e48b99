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


@pytest.fixture(autouse=True, scope="session")
def sb3_log_dir(tmp_path_factory):
    """SB3 makes a new ``$TMPDIR/SB3-<date>`` folder at every ``learn()`` without a logger of its own; the suite's
    go into one folder of pytest's temporary tree (which pytest prunes), notebooks' kernels included."""
    if "SB3_LOGDIR" not in os.environ:
        os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3_logs"))
    yield os.environ["SB3_LOGDIR"]
