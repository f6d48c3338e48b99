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
# The agent's action runs only if the critic rates it higher: $Q(s,a^a) > Q(s,a^b) + m$, with margin $m = 0$ in
# both rules trained here. Two rules side by side: **the paper's plain rule** (SB3's usual critic target) and
# **this package's default** (DDPG with two critics: the critic's target values the combined policy, with the
# twin-critic minimum); see `docs/q_switch.md` for why. The dotted curves are the paper's own (plain rule),
# read from its PDF.
#
# **What to look for:** whether each rule's $\pi^c$ ends above the dashed $\pi^b$ line, seed by seed (thin
# lines); the agent share of test steps against the paper's "over 90 % baseline steps" (a share under 0.1); in
# the second figure, whether the Q switch hands more *training* steps to the agent early on than agent decision.
# Then the held-out check: the default rule was chosen on seeds 0-1, so it is shown again on seeds 5-9 and a
# test set no choice saw, and its margin is raised at evaluation time to trade agent share for goal rate.

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2

# %%
from shadowrl.experiments.registry import FIGURES
from shadowrl.notebooks import prepare
from shadowrl.report import confirmation, curves, document

prof = prepare(profile, data_dir, figures_dir, train_missing, workers, experiments=FIGURES["fig4_q_switch"])

# %%
fig, share = curves.fig4_q_switch(prof, data_dir, figures_dir)
fig

# %%
share

# %% [markdown]
# **Held-out seeds.** The default rule on seeds 0-4 (chosen on 0-1) and 5-9 (never used for a choice), each on
# the default and the held-out test set; the criterion was written down before the held-out runs.

# %%
heldout, verdict, tradeoff, tradeoff_sentence = document.heldout_confirmation(data_dir, figures_dir, profile)
print(verdict)
confirmation.render_heldout(heldout)

# %% [markdown]
# **Margin trade-off.** The held-out models with the decision margin $m$ raised at evaluation time only:
# goal rate of $\pi^c$ against the agent's share of test steps, one thin line per seed.

# %%
print(tradeoff_sentence)
tradeoff.groupby("margin")[["goal_rate", "agent_share"]].mean() if len(tradeoff) else tradeoff

# %% [markdown]
# **What we found**, generated from the results:

# %%
from shadowrl.report import findings  # noqa: E402

findings.final_results(prof, data_dir, ["q_switch_sparse_eps002", "q_switch_plain_sparse_eps002", "agent_only_sparse_eps002"])
