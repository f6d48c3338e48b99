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
# # 10. Shadow mode against its peers
#
# Shadow mode exists so that a system keeps running well while an agent learns on it. Its peers on the same task,
# test set and budget: plain RL (the agent-only runs, with the same baseline prefix), **jump-start RL** (the guide,
# our baseline, acts for the first $h$ steps; curriculum and random horizon; the agent alone is deployed) and
# **residual RL** (the agent learns a correction $a^r$, the system runs $\mathrm{clip}(a^b + a^r)$). For each: the
# deployed policy on the test set, and what the system suffered while it learned, against the baseline's
# counterfactual on the same scenarios. Shadow mode appears with the Q switch (both rules), with the shipped
# agent decision, and with the best screened agent-decision variant (profile `peers_ad`, notebook 09); in the sparse
# setting both agent-decision arms run at the paper's λ=2 (the table's note), so each method keeps one colour in both panels.
#
# **What to look for:** arms that end above $\pi^b$ (k of n seeds) *and* kept the cumulative regret low while
# learning; the fraction of training episodes that went worse than the baseline would have. Until every arm's runs
# are in, it says how far they are; this notebook never trains.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2

# %%
import os

from IPython.display import Image, Markdown, display

from shadowrl.notebooks import prepare
from shadowrl.report import comparison

prof = prepare(profile, data_dir, figures_dir, train_missing, workers)
peer_report = comparison.report(data_dir, figures_dir)
comparison.render_table(peer_report.table)

# %% [markdown]
# Regret over training (thin: seeds) and the final deployed goal rate against the cost of learning; then the
# jump-start curriculum's guide horizon over training. JSRL deploys the agent alone, which is what the
# curriculum trains towards only where $h$ reached 0; the table's note counts those seeds. The guide's successful
# episodes here are short, so even an agent that stands still passes the early stages (decision 0015 (docs/decisions/0015-jump-start-rl.md), "What H = 50 means
# on this task").

# %%
for name in ("peers_regret", "peers_tradeoff", "peers_jsrl_horizon"):  # one display each: a list of images prints as text
    if os.path.exists(os.path.join(figures_dir, f"{name}.png")):
        display(Image(filename=os.path.join(figures_dir, f"{name}.png")))

# %% [markdown]
# **What we found**, generated from the table:

# %%
Markdown(peer_report.summary)

# %% [markdown]
# **Follow-up: the curriculum's $H$** (profile `peers_jsrl_h10`; the reason and the rule, written before its runs, are in
# decision 0015 (docs/decisions/0015-jump-start-rl.md), "What H = 50 means on this task"). The same curriculum with $H = 10$, the baseline's longest
# successful episode here, against the shipped $H = 50$, seed by seed.

# %%
if len(peer_report.followup):
    display(peer_report.followup)
Markdown(peer_report.followup_summary)
