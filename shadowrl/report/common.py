"""What the report's figure and table modules share: where tables go, the reach-avoid env at one ε, the paper's curves."""

from __future__ import annotations

import os
from typing import Optional

import gymnasium as gym
import numpy as np
import pandas as pd

import shadowrl
from shadowrl.report import paper as paper_curves
from shadowrl.shadow.combined import baseline_policy
from shadowrl.tasks.reach_avoid.baseline import go_to_goal

DEFAULT_HEATMAP_SCENARIO = {"agent": (2.0, 5.0), "goal": (7.5, 5.0), "obstacle": ((5.5, 3.5), (5.5, 6.5))}


PAPER_FIG5_SCENARIO = {"agent": (2.0, 2.0), "goal": (9.75, 0.4), "obstacle": ((5.0, 0.0), (5.0, 5.1))}
"""The layout of the paper's Fig. 5 as read off its rendered image (red bar at x=5 from y=0 to about 5.1; goal
circle near (9.75, 0.4)); the agent position is irrelevant to a map over all positions."""


def tables_dir(figures_dir: str) -> str:
    return os.path.join(figures_dir, "tables")


def reach_avoid_env(epsilon: float, reward: str = "sparse"):
    return lambda: gym.make(shadowrl.ENV_ID, epsilon=epsilon, reward=reward)


def unit_policy():
    return baseline_policy(go_to_goal, -np.ones(2), np.ones(2))


def paper_curves_or_none(data_dir: str) -> Optional[pd.DataFrame]:
    """The paper's extracted curves (``data/paper/curves.csv``), or None where the file is absent."""
    try:
        return paper_curves.load_curves(data_dir)
    except FileNotFoundError:
        return None
