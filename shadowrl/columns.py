"""The stable column names of the result CSVs, in one place.

``eval.csv`` (one row per evaluation and policy, long format):

- ``timesteps``: learner steps (SB3 ``num_timesteps``) when the evaluation ran; prefix steps excluded
- ``policy``: ``agent`` (pi^a), ``baseline`` (pi^b) or ``combined`` (pi^c)
- ``return_mean``, ``return_std``: mean and std of the episode return over the test set
- ``goal_rate``: share of test episodes that reach the goal
- ``collision_rate``: share of test episodes with at least one collision
- ``agent_share``: share of all test steps in which the agent's action ran (1 for pi^a, 0 for pi^b)
- ``start_distance``, ``final_distance``: mean distance to the goal at the start and at the end
  of the test episodes (from ``info["distance"]``; NaN for envs without it)
- ``episodes``: number of test episodes

``train.csv`` (one row per training episode, in order):

- ``episode``: 1-based episode index (episodes that ended inside the prefix are not rows; their
  regret is 0 by construction, and ``prefix_only_episodes`` counts them)
- ``timesteps``: learner steps at the end of the episode
- ``env_steps``: system steps so far, prefix steps included
- ``return``: episode return on the system, prefix included, without the lambda penalty
- ``length``: episode length, prefix included
- ``goal_reached``: 1 if the episode reached the goal
- ``collisions``: collisions in the episode
- ``agent_steps``, ``agent_share``: steps in which the agent's action ran, and that over ``length``
- ``t_train``: drawn prefix length; ``prefix_length``: prefix steps actually run
- ``baseline_return``: return of the baseline alone from the same start scenario, in the episode's own noise
  (counterfactual: the env generator's state after the prefix's draw is restored, see ``BaselinePrefix``)
- ``regret``: ``baseline_return - return`` (positive = reward lost against the baseline)
- ``cumulative_regret``: running sum of ``regret``
- ``prefix_only_episodes``: episodes so far that ended during the prefix
- ``baseline_goal_reached``, ``baseline_collisions``: the counterfactual's goal and collisions, as ``goal_reached``
  and ``collisions`` of the episode (runs made before 2026-12-17 lack these two columns)
"""

import numpy as np

EVAL_COLUMNS = (
    "timesteps",
    "policy",
    "return_mean",
    "return_std",
    "goal_rate",
    "collision_rate",
    "agent_share",
    "start_distance",
    "final_distance",
    "episodes",
)

TRAIN_COLUMNS = (
    "episode",
    "timesteps",
    "env_steps",
    "return",
    "length",
    "goal_reached",
    "collisions",
    "agent_steps",
    "agent_share",
    "t_train",
    "prefix_length",
    "baseline_return",
    "regret",
    "cumulative_regret",
    "prefix_only_episodes",
    "baseline_goal_reached",
    "baseline_collisions",
)

POLICIES = ("agent", "baseline", "combined")

# A training episode's return adds the prefix's return to the rest of the episode, the counterfactual sums its
# rewards in one run, so an episode identical to the baseline's can show a regret of about 1e-13 either way.
REGRET_TIE_TOLERANCE = 1e-9
"""Regret within this share of the baseline's return (at least this much in absolute terms) is a tie, not a loss."""


def worse_than_baseline(regret, baseline_return):
    """Whether each training episode lost reward against the baseline's counterfactual, by more than float
    summation noise (``REGRET_TIE_TOLERANCE``). NaN regret (no counterfactual) is not worse. Takes arrays or Series."""
    regret, baseline_return = np.asarray(regret, dtype=float), np.asarray(baseline_return, dtype=float)
    return regret > REGRET_TIE_TOLERANCE * np.maximum(1.0, np.abs(baseline_return))
