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
# # 11. Shadow mode on a system nobody here designed: the lunar lander in wind
#
# Every other notebook uses the reach-avoid task, its obstacle placement and its go-to-goal baseline, all designed
# in this package. Here the system is Gymnasium's `LunarLanderContinuous-v3`, **unchanged**, in wind at Gymnasium's
# documented maximum, and the baseline is Gymnasium's own **heuristic pilot**, unchanged: a hand-tuned PD law
# written for calm air, which crashes often in wind. Every arm is TD3 with rl-baselines3-zoo's settings for this env:
# plain RL (same prefix), the Q switch with the package's default rule, agent decision (`AgentDecisionTD3`),
# residual RL and jump-start RL. In **calm air** the pilot is near-optimal, and shadow mode must make nothing worse.
#
# **What to look for:** whether $\pi^c$ ends above $\pi^b$ in return *and* crashes less (k of 5 seeds); whether
# training crashed more often than $\pi^b$ would have from the same starts; the cumulative regret against the
# peers; and in calm air, whether anything got worse. The claims and their rules were written before the runs
# (decision 0021 (docs/decisions/0021-lunar-lander.md)). This notebook never trains: missing runs are listed with the command
# that makes them.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
episode_experiments = ["lunar_q_switch", "lunar_agent_decision"]
episode_reset_seed = 2000000

# %%
from IPython.display import Markdown, display

from shadowrl.notebooks import prepare
from shadowrl.report import lunar_lander, lunar_plots

prof = prepare(profile, data_dir, figures_dir, train_missing, workers)
result = lunar_lander.report(data_dir, figures_dir)
Markdown(lunar_lander.section(profile, data_dir, figures_dir, result))

# %% [markdown]
# ## Learning curves, seed by seed, and crashes while learning
#
# Top: each seed's deployed policy on the test set (50 episodes) against learner steps; dashed: $\pi^b$. Bottom:
# the share of training episodes that crashed, per tenth of the run; dotted: $\pi^b$ from the same reset seeds.

# %%
for shown in (lunar_lander.WIND_PROFILE, lunar_lander.CALM_PROFILE, lunar_lander.CHOICE_PROFILE, lunar_lander.FIX_PROFILE):
    fig = lunar_plots.learning_curves(shown, data_dir, figures_dir)
    display(fig if fig is not None else Markdown(f"`{shown}`: no run has landed yet."))

# %% [markdown]
# ## Where the harm starts: training by phase of the run
#
# The calm choice runs and the fix candidates, pooled over their seeds: the warm-up (π^b acts), the first $10^4$
# learner steps, the middle, and the last $3 \cdot 10^4$ steps. An episode counts in the phase in which it ends.

# %%
Markdown(result["phases"].to_markdown(index=False)) if len(result["phases"]) else Markdown("No choice or fix run has landed yet.")

# %% [markdown]
# ## The deployed policies, one dot per seed

# %%
for shown, runs in ((lunar_lander.WIND_PROFILE, result["wind"]), (lunar_lander.CALM_PROFILE, result["calm"])):
    fig = lunar_plots.deployed(runs, shown, figures_dir)
    display(fig if fig is not None else Markdown(f"`{shown}`: no run has landed yet."))

# %% [markdown]
# ## $\pi^c$ against $\pi^b$, start by start
#
# Both policies fly the same 50 held-out starts, so each seed's saved $\pi^c$ can be compared with $\pi^b$ episode by
# episode: the mean return difference with $\pm 2$ paired standard errors. A bar that crosses zero does not tell
# $\pi^c$ from $\pi^b$, whatever claim 1's count of seeds above $\pi^b$ says. This reading was added after the runs;
# the claims keep the rules written before them.

# %%
fig = lunar_plots.paired_plot(result, figures_dir)
fig if fig is not None else Markdown("No shadow-arm run has landed yet.")

# %% [markdown]
# ## One episode of $\pi^c$ in wind, coloured by who acted
#
# Rendered by the env itself (`render_mode="rgb_array"`) from the saved shadow-arm models of one seed, all from the
# same start (the first reset seed of the held-out test set), with $\pi^b$ alone on top for reference. Orange frames:
# the agent's action ran; blue: the pilot's.

# %%
fig = lunar_plots.episode_strip(data_dir, figures_dir, experiments=episode_experiments, reset_seed=episode_reset_seed)
fig if fig is not None else Markdown(f"No saved model of {', '.join(f'`{e}`' for e in episode_experiments)} yet.")
