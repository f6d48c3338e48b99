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
# # 9. Agent decision: screening the readings of the paper
#
# With the shipped settings every agent-decision seed ends either as $\pi^c = \pi^b$ exactly or with the agent
# running most steps and reaching no goal. The paper's text admits several implementations; the study profile
# `ad_screen` trains each one (a *variant*) on three experiments and seeds 0-2 for $5\cdot10^4$ steps. The control
# is the shipped `reduced` run of the same experiment and seed read at the same step (exact, since the runs are
# deterministic). The criterion was written into `docs/decisions.md` before the runs.
#
# **What to look for:** variants whose $\pi^c$ ends above $\pi^b$ (positive $\Delta$) in the dense and the $\lambda=2$
# experiments, without *frozen* runs (agent share stuck at exactly 0 or 1); and, in the curves, seeds that still
# move at $5\cdot10^4$ steps. The study is resumable and may be incomplete: the note says how many runs are done.
# The screen is staged (decision 0010 (docs/decisions/0010-staged-screening-probe-first.md)): each variant first runs two *probe* runs (dense and
# $\lambda=2$, seed 0); a variant below $\pi^b$ in both stops there, the others run all nine. Once a complete
# variant qualifies with some $k$, a variant that can no longer reach that $k$ (its $k$ so far plus its missing
# ranked runs) is *out of reach*: no result of its missing runs could change the choice, so they are skipped.
# So stage 2 makes the ranked runs first, a seed at a time, and a variant's $\lambda=0$ runs only while it is in reach.
# A variant whose ranked runs are all done is out of reach too once it ranks below the second of two complete
# variants tied at the leader's $k$ (its mean $\Delta$ is final, and its frozen count can only grow).
# The "stage" column says where each variant stands. The variant(s) it chooses are then confirmed on seeds 5-9
# and a held-out test set (last part).

# %% tags=["parameters"]
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
study = "ad_screen"

# %%
from shadowrl.notebooks import prepare
from shadowrl.report import screening, variant_confirmation

prof = prepare(profile, data_dir, figures_dir, train_missing, workers)
table, verdicts, runs, note = screening.report(study, data_dir, figures_dir)
print(note)

# %% [markdown]
# One row per variant: complete variants first, ranked by the criterion ($k$ = runs of the two ranked experiments
# with $\pi^c$ above $\pi^b$, then fewer frozen runs, then the mean $\Delta$); then the control and the variants still
# in the staged screen. "qualifies" needs a complete variant, $k \ge 3$ of 6 and more than the control.

# %%
screening.render_summary(table)

# %% [markdown]
# The eight readings, each with the variants that carry it (a variant may carry several) and whether
# it is finished: measured (a variant complete or dropped at the probe) or excluded (out of reach, with its bound).

# %%
screening.readings_table(study, table)

# %% [markdown]
# The three agent-decision claims of the paper, judged per seed at the screening budget for each variant:

# %%
verdicts

# %% [markdown]
# Run by run: the final goal rate, $\Delta$, the agent share, whether the share froze at 0 ($\pi^b$) or 1 (agent),
# and the evaluation from which it never moved again:

# %%
runs if len(runs) else note

# %% [markdown]
# Per-seed curves (thin lines; the control dashed):

# %%
from IPython.display import Image  # noqa: E402

Image(filename=f"{figures_dir}/screening_{study}.png") if len(table) else note

# %% [markdown]
# ## Why the decision freezes: the decision entry while it trains
#
# `scripts/diagnose_decision.py` reruns a few runs for their first $10^4$ steps with a probe attached (it only
# reads, so each is the same run as the cached one; the table says whether the evaluations matched). On 512 states
# of the baseline's own trajectories it records the decision's value *before* the tanh, the share of states where
# the agent would act, and which side the critic prefers, $Q(s,[a^a,+1])$ or $Q(s,[a^a,-1])$. Past $|{\rm pre}| = 3$
# the tanh passes under 1 % of the critic's gradient: the decision cannot move, whatever the critic prefers.

# %%
from shadowrl.report import diagnostics  # noqa: E402

probe_table, probe_note = diagnostics.probe_report(data_dir, figures_dir)
diagnostics.render_probe(probe_table) if len(probe_table) else probe_note

# %%
Image(filename=f"{figures_dir}/decision_probe.png") if len(probe_table) else probe_note

# %%
from shadowrl.report import findings  # noqa: E402

findings.probe_findings(probe_table)

# %% [markdown]
# **What we found**, generated from the screening table:

# %%
findings.screening_findings(table, note)

# %% [markdown]
# ## Confirmation on held-out seeds
#
# The chosen variant(s) on fresh seeds 5-9, a test set the screen never saw (scenario seeds 2,000,000+), $10^5$
# steps, every agent-decision experiment (dense and the $\lambda$ sweep). Confirmed if $\pi^c$ beats $\pi^b$ in at
# least 4 of 5 seeds in both the dense and the $\lambda=2$ experiment (criterion written before the runs).
# The screen's leader may be confirmed before the screen ends; the note says, for each variant, whether it
# is the screen's choice or its leader confirmed early.

# %%
# the screen's summary above names each confirmed variant's role (its choice, or its leader confirmed early)
screen = table if study == screening.SCREEN_PROFILE else None
confirm_table, confirm_verdicts, confirm_note = variant_confirmation.confirmation_report(data_dir, figures_dir, screen=screen)
findings.confirmation_findings(confirm_table, confirm_note)

# %% [markdown]
# Per experiment, the seed counts behind the criterion; the three claims judged per seed; per-seed curves (each
# shown once the runs exist; the note above says what is missing):

# %%
from IPython.display import display  # noqa: E402

for shown in (variant_confirmation.render_confirmation(confirm_table), confirm_verdicts):
    if len(shown):
        display(shown)
Image(filename=f"{figures_dir}/confirmation_{variant_confirmation.CONFIRM_PROFILE}.png") if len(confirm_table) else None

# %% [markdown]
# ## How far agent decision goes towards "over 90 % baseline steps"
#
# The paper says $\pi^c$ beats $\pi^b$ while the baseline acts in over 90 % of steps. For agent decision the share
# of agent steps at deployment is set by the threshold $\eta$ on $a_{decision}$: here the saved models of the DDPG
# form (`twin_min_invert_linear`, seeds 5-9, held-out test set) are evaluated at raised $\eta$, with no retraining.
# Each number is a stored evaluation beside its model, so this cell reads, and computes only what is missing.

# %%
from shadowrl.report import document, eta_tradeoff  # noqa: E402

document.write_agent_decision(profile, data_dir, figures_dir)  # reproduction/agent_decision.md: this notebook is its one writer
eta_table = eta_tradeoff.tradeoff(data_dir)
print(eta_tradeoff.summary(eta_table, data_dir))
eta_tradeoff.figure(eta_table, None) if len(eta_table) else None
