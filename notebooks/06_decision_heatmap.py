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
# # 6. Decision heatmap (Fig. 5)
#
# For a fixed goal ($\epsilon=0.02$) and obstacle, the trained Q-switch critic is queried at every agent position.
#
# **Why three panels.** The paper plots the ratio $Q(s,a^a)/Q(s,a^b)$ and reads "the agent acts where it is above 1".
# That reading equals the switch's rule $Q(s,a^a) > Q(s,a^b)$ only where $Q(s,a^b) > 0$; where $Q(s,a^b) < 0$ a
# ratio above 1 means the agent's action looks *worse*. How often that happens is measured below (column
# `q_baseline_negative`), not assumed. So we show the ratio as the paper does, the difference
# $Q(s,a^a) - Q(s,a^b)$ that the switch compares, and the map of who acts. The dashed contour encloses the
# positions from which the baseline alone gets stuck. Where the two actions agree (white; both often saturate at
# the same corner), who acts changes nothing and the two Q values differ only by rounding, so those positions
# count as neither (column `same_action_fraction`; docs/decisions.md).
#
# **What to look for:** whether the agent's region (orange in the right panel) lies behind the obstacle, inside the
# dashed contour, and the baseline's elsewhere, as in the paper's Fig. 5 (shown at the end); and whether that
# holds for every seed and over several scenarios, not only the one drawn.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
seed = 0
grid_size = 81
scenario = {"agent": (2.0, 5.0), "goal": (7.5, 5.0), "obstacle": ((5.5, 3.5), (5.5, 6.5))}

# %%
from shadowrl.experiments.registry import HEATMAP_EXPERIMENT
from shadowrl.notebooks import prepare
from shadowrl.report import heatmap

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=[HEATMAP_EXPERIMENT])

# %%
fig, stats = heatmap.fig5_heatmap(prof, data_dir, figures_dir, seed=seed, scenario=scenario, grid_size=grid_size)
fig

# %% [markdown]
# Per seed: the agent's share of positions where the baseline is stuck vs elsewhere, how often the ratio reading
# agrees with the real decision, and the share of positions with $Q(s,a^b) < 0$.

# %%
stats

# %% [markdown]
# The ratio reading against the real rule, from the numbers above:

# %%
print(heatmap.ratio_reading_sentence(stats))

# %% [markdown]
# **Over several scenarios.** The same statistics per seed, averaged over the first test scenarios in which the
# baseline gets stuck (this is what the reproduction table judges, with a margin: blocked share minus free share).

# %%
seed_stats = heatmap.heatmap_seed_stats(prof, data_dir)
seed_stats

# %% [markdown]
# **The paper's Fig. 5**, rendered from its PDF by `scripts/extract_paper_curves.py`, beside our ratio map on the same
# layout (obstacle at $x=5$ up from the floor, goal bottom right, as read off the paper's image). Both colour the ratio
# $Q(s,a^a)/Q(s,a^b)$ (yellow: the agent's action rated higher).

# %%
heatmap.fig5_beside_paper(prof, data_dir, figures_dir, seed=seed, grid_size=grid_size)

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings  # noqa: E402
from shadowrl.report.reproduction import HEATMAP_MARGIN  # noqa: E402

findings.heatmap_findings(seed_stats, HEATMAP_MARGIN)
