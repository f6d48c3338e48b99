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
# # 2. Agent only: DDPG without shadow mode (Fig. 2)
#
# Test return, goal-reaching rate and final distance to the goal of $\pi^a$ during training, for sparse and
# dense rewards and $\epsilon \in \{0.02, 0.2\}$; mean ± std over seeds. The paper reports that the sparse
# agent learns nothing, and the dense one moves toward the goal but misses it, more so at $\epsilon=0.02$.
# Our agent-only runs use the same baseline prefix as shadow mode (the paper's data files are named `_jsrl`),
# but the agent alone acts after it.
#
# **What to look for:** whether $\pi^a$'s goal rate leaves zero at all, seed by seed (thin lines); whether the dense-reward agents end nearer the goal than they start (final distance below its value at step 0); and how far our curves are from the paper's (dotted) at the same step.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2

# %%
from shadowrl.experiments.registry import FIGURES
from shadowrl.notebooks import prepare
from shadowrl.report import curves

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=FIGURES["fig2_agent_only"])

# %%
curves.fig2_agent_only(prof, data_dir, figures_dir)

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings

findings.final_results(prof, data_dir, FIGURES["fig2_agent_only"])
