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
# # 7. Training-time regret
#
# Shadow mode's selling point is that the system keeps working well *while* the agent trains. For every training
# episode we replay its start scenario with the baseline alone (exact in simulation) and record
# regret = baseline return − episode return. Curves show the cumulative sum (mean ± std over seeds); below zero
# means training in shadow mode already earned more than the baseline would have. The paper argues this but never
# plots it.
#
# **What to look for:** curves that fall below zero (training in shadow mode already earned more than the baseline alone) and how soon; the agent-only runs show what training without a baseline costs the system.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2

# %%
from IPython.display import display

from shadowrl.notebooks import prepare
from shadowrl.report import curves

EXPERIMENTS = ["q_switch_sparse_eps002", "q_switch_plain_sparse_eps002", "agent_decision_sparse_eps002_lam2",
               "agent_decision_sparse_eps002", "agent_decision_dense_eps02", "agent_only_sparse_eps002", "agent_only_dense_eps02"]
prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=EXPERIMENTS)

# %%
fig, table = curves.regret(prof, data_dir, figures_dir)
display(fig, table)

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import analysis, findings

findings.regret_findings(table, analysis.load_train(prof, EXPERIMENTS, data_dir))
