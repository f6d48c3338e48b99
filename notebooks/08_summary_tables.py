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
# # 8. Summary tables and the reproduction table
#
# Final test-set performance of every experiment ($\pi^a$, $\pi^b$, $\pi^c$; mean ± std over seeds, and the IQM of
# the goal rate with a 95 % bootstrap CI from `rliable`). Then **the reproduction table**: each claim of the paper's
# results section, our measured value at this profile's budget, and a verdict by the fixed rules in
# `shadowrl/report/reproduction.py`. Tables are written to `figures/tables/` as CSV, Markdown and LaTeX.
#
# **What to look for:** the verdict column and, beside it, the seed counts: a claim that holds in 2 of 5 seeds is a split, not a weak success; the two paper columns say whether the paper's own curve was already where ours is at this budget.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
heatmap_grid_size = 41

# %%
import os

from IPython.display import Image, display

from shadowrl.experiments.registry import EXPERIMENTS
from shadowrl.notebooks import prepare
from shadowrl.report import document, heatmap, tables

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=list(EXPERIMENTS))

# %%
final, iqm = tables.summary_tables(prof, data_dir, figures_dir)
display(Image(filename=os.path.join(figures_dir, "final_goal_rates.png")))
final

# %%
iqm

# %%
heatmap_stats = heatmap.heatmap_seed_stats(prof, data_dir, grid_size=heatmap_grid_size)
document.reproduction(prof, data_dir, figures_dir, heatmap_stats)

# %% [markdown]
# The agent share behind "over 90 % baseline steps", under each reading of the paper's words (test-time steps of
# $\pi^c$; training steps with and without the baseline prefix), with the seeds in which it is below 0.1:

# %%
tables.agent_share_table(prof, data_dir, figures_dir)

# %% [markdown]
# Is each claim's curve still moving at the end of the budget? Goal rate and return averaged over the
# last 20 % of training and the 20 % before (π^a for agent-only runs, π^c otherwise):

# %%
tables.learning_trend(prof, data_dir, figures_dir)

# %% [markdown]
# Seed by seed: each claim's final numbers for every seed, and the constant corner action whose test-set
# signature (mean final distance and collision rate, second table) π^a matches, if any: a saturated actor.

# %%
per_seed, constant_action_signatures = tables.per_seed_final(prof, data_dir, figures_dir)
per_seed

# %%
constant_action_signatures

# %% [markdown]
# Compute used, from every run's `meta.json` (one core per run):

# %%
tables.compute_table(prof, data_dir, figures_dir)

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings

findings.verdict_findings(tables.reproduction_table_from_file(figures_dir))
