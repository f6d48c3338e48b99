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
# # 3. Control authority by agent (Fig. 3)
#
# The agent outputs an extra action $a^{decision}\in[0,1]$; its own action runs if $a^{decision} > \eta = 0.5$.
# Curves: $\pi^c$ with a dense reward ($\epsilon=0.2$), $\pi^c_{reg}$ with a sparse reward, $\epsilon=0.02$ and the
# penalty $\lambda=2$, the same without the penalty (which the paper says collapses to $\pi^b$), and $\pi^a$ trained
# without shadow mode. The dashed line is $\pi^b$ on the same test set.
#
# **What to look for:** seeds that end *exactly* on the $\pi^b$ line with agent share 0 (the decision collapsed onto the baseline) against seeds whose agent share stays high; whether any $\pi^c$ climbs above $\pi^b$ the way the paper's dotted curves do.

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

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=FIGURES["fig3_agent_decision"])

# %%
curves.fig3_agent_decision(prof, data_dir, figures_dir)

# %% [markdown]
# The same figure for each agent-decision variant confirmed on held-out seeds (profile `ad_confirm`, seeds 5-9, a
# test set the variant's screen never saw; notebook 09 and docs/decisions.md), once its runs exist:

# %%
from IPython.display import display  # noqa: E402

from shadowrl.report import variant_confirmation  # noqa: E402

confirmed = variant_confirmation.confirmed_variants(data_dir)
for variant in confirmed:
    display(curves.fig3_agent_decision(prof, data_dir, figures_dir, variant=variant))
"confirmed variants: " + (", ".join(confirmed) or "none yet (see notebook 09)")

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings

findings.final_results(prof, data_dir, FIGURES["fig3_agent_decision"])
