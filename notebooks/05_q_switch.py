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
# # 5. Control authority by Q-value (Fig. 4)
#
# The agent's action runs only if the critic rates it higher: $Q(s,a^a) > Q(s,a^b)$ (+ a margin in our default
# rule). Two rules side by side: **the paper's plain rule** (SB3's usual critic target, no margin) and **our
# default** (the critic's target values the combined policy, and the agent must win by a margin); see
# `docs/q_switch.md` for why. The second figure shows the agent's share of *training* steps for both
# switch types: the paper says the Q switch hands more steps to the agent early on.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = True
workers = 2

# %%
from shadowrl import figures
from shadowrl.experiments.registry import FIGURES
from shadowrl.notebooks import prepare

prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=FIGURES["fig4_q_switch"])

# %%
curves, share = figures.fig4_q_switch(profile, data_dir, figures_dir)
curves

# %%
share
