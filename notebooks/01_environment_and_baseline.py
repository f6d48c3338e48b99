# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python (shadowrl)
#     language: python
#     name: shadowrl
# ---

# %% [markdown]
# # 1. The reach-avoid task and the go-to-goal baseline
#
# The demo of *Reinforcement Learning in Shadow Mode* (Sec. 5.1): a point in the square $[0,10]^2$
# must reach a goal (right half) from a start (left half). In 95 % of scenarios a line-segment obstacle
# lies across the way; a step that touches it is a *collision* and the agent stays put.
#
# The **baseline** steps straight at the goal, $a^b = \mathrm{clip}(g - p, -1, 1)$. Without an obstacle
# that is optimal. With one, it walks into it and stays stuck, which is where an RL agent can help.
#
# **What to look for:** how often the obstacle stops the baseline (its goal rate is the bar every combined policy must clear), and in Fig. 1b where the trained switch hands control to the agent: around the obstacle, or everywhere.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
test_episodes = 100
n_scenarios = 8
seed = 0

# %%
from shadowrl.experiments.registry import HEATMAP_EXPERIMENT
from shadowrl.notebooks import prepare
from shadowrl.report import environment

prof = prepare(profile, data_dir, figures_dir, train_missing, workers)

# %% [markdown]
# ## Scenarios, and why the baseline gets stuck
# The first test scenarios with the baseline's path. Red: obstacle; green: goal (the small disc is the
# $\epsilon$-ball; the circle only marks it).

# %%
environment.scenario_gallery(figures_dir, n=n_scenarios, epsilon=0.02)

# %% [markdown]
# ## The two rewards
# Sparse: $+500$ on reaching the goal, $-1$ otherwise. Dense adds $2(d_{t-1}-d_t)$ and $-2$ per collision.

# %%
environment.reward_examples(figures_dir)

# %% [markdown]
# ## The baseline's goal rate on the fixed test set
# Since the baseline lands exactly on the goal whenever nothing is in the way, $\epsilon$ does not change
# its goal rate: it fails exactly in the scenarios where the obstacle blocks it.

# %%
environment.baseline_goal_rates(figures_dir, test_episodes=test_episodes)

# %% [markdown]
# ## Fig. 1b: one episode of the combined agent
# Solid arrows: the action that ran; dashed: the alternative the switch rejected. Colour: who acted.
# The trained model is the Q-switch run that also feeds the heatmap (notebook 6).

# %%
prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=[HEATMAP_EXPERIMENT])
environment.combined_episode(prof, data_dir, figures_dir, seed=seed)

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings

findings.baseline_findings(environment.baseline_goal_rates(figures_dir, test_episodes=test_episodes))
