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
# # 4. Regularisation sweep
#
# Agent decision, sparse reward, $\epsilon=0.02$, with the penalty $r^{reg} = -\lambda\lVert a^a - a^b\rVert$ for
# $\lambda \in \{0, 0.5, 1, 2, 4\}$: final return, goal rate and agent share of $\pi^c$, mean ± std over seeds
# (the error bars show the variance across seeds the paper says $\lambda$ reduces).
#
# **What to look for:** whether the goal rate rises with $\lambda$ and the error bars shrink, as the paper says, or whether the seeds simply split between $\pi^b$ and failure at every $\lambda$ (then the means barely move).

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2

# %%
from IPython.display import display

from shadowrl.experiments.registry import FIGURES
from shadowrl.notebooks import prepare
from shadowrl.report import curves

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=FIGURES["lambda_sweep"])

# %%
fig, table = curves.lambda_sweep(prof, data_dir, figures_dir)
display(fig, table)

# %% [markdown]
# The same figure for each agent-decision variant confirmed on held-out seeds (profile `ad_confirm`, seeds 5-9, a
# test set the variant's screen never saw; notebook 09 and docs/decisions.md), once its runs exist:

# %%
from shadowrl.report import variant_confirmation  # noqa: E402

confirmed = variant_confirmation.confirmed_variants(data_dir)
for variant in confirmed:
    display(*curves.lambda_sweep(prof, data_dir, figures_dir, variant=variant))
"confirmed variants: " + (", ".join(confirmed) or "none yet (see notebook 09)")

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings

findings.final_results(prof, data_dir, FIGURES["lambda_sweep"])
