"""The named experiments: one per curve of the paper's figures and tables, and a few more.

Budgets (steps, seeds, evaluation cadence) come from a profile (``profiles/*.yaml``), never from here.
"""

from __future__ import annotations

from typing import Any

from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.settings import AgentSwitchSettings, PeerSettings

# The Q switch's rules come from the library's presets (shadowrl.shadow.q_switch.Q_SWITCH_PRESETS; docs/q_switch.md).
DEFAULT_Q_SWITCH = {"preset": "default"}
PAPER_Q_SWITCH = {"preset": "paper"}
LAMBDA_SWEEP = (0.0, 0.5, 1.0, 2.0, 4.0)
HEATMAP_EXPERIMENT = "q_switch_sparse_eps002"
"""The run whose saved models feed the decision heatmap (Fig. 5)."""


def _flat(**settings: Any) -> ExperimentConfig:
    """A config from flat settings (``q_margin``, ``learning_rate``), as a profile writes them."""
    return ExperimentConfig.from_dict(settings)


def _lam_name(lam: float) -> str:
    return "agent_decision_sparse_eps002" + ("" if lam == 0 else f"_lam{lam:g}".replace(".", "p"))


def _build() -> dict[str, ExperimentConfig]:
    exps: list[ExperimentConfig] = []
    # Fig. 2: plain DDPG (with the same baseline prefix, as the paper's "_jsrl" data files suggest).
    for reward in ("sparse", "dense"):
        for eps, tag in ((0.02, "eps002"), (0.2, "eps02")):
            exps.append(
                ExperimentConfig(
                    name=f"agent_only_{reward}_{tag}",
                    switch="none",
                    task_options={"reward": reward, "epsilon": eps},
                    description=f"pi^a only, {reward}, eps={eps:g}",
                )
            )
    # Fig. 3 and the lambda sweep: control authority by agent.
    exps.append(
        ExperimentConfig(
            name="agent_decision_dense_eps02",
            switch="agent",
            task_options={"reward": "dense", "epsilon": 0.2},
            description="agent decision, dense, eps=0.2",
        )
    )
    for lam in LAMBDA_SWEEP:
        exps.append(
            ExperimentConfig(
                name=_lam_name(lam),
                switch="agent",
                task_options={"reward": "sparse", "epsilon": 0.02},
                agent=AgentSwitchSettings(lam=lam),
                description=f"agent decision, sparse, eps=0.02, lambda={lam:g}",
            )
        )
    # Fig. 4 and 5: control authority by Q-value, our default rule and the paper's plain rule.
    exps.append(
        ExperimentConfig(
            name="q_switch_sparse_eps002",
            switch="q",
            task_options={"reward": "sparse", "epsilon": 0.02},
            save_model=True,
            description="Q switch (switch target, twin-critic min), sparse, eps=0.02",
            **DEFAULT_Q_SWITCH,
        )
    )
    exps.append(
        ExperimentConfig(
            name="q_switch_plain_sparse_eps002",
            switch="q",
            task_options={"reward": "sparse", "epsilon": 0.02},
            description="Q switch, paper's plain rule, sparse, eps=0.02",
            **PAPER_Q_SWITCH,
        )
    )
    return {e.name: e for e in exps}


EXPERIMENTS: dict[str, ExperimentConfig] = _build()
"""The paper's experiments: a profile without an ``experiments`` list covers exactly these."""

PEER_SETTINGS = (("sparse", 0.02, "sparse_eps002"), ("dense", 0.2, "dense_eps02"))


def _build_peers() -> dict[str, ExperimentConfig]:
    """Shadow mode's peers (issue 14) in the two settings, and the shadow-mode arms the paper set lacks there."""
    exps: list[ExperimentConfig] = []
    for reward, eps, tag in PEER_SETTINGS:
        for peer, label in (
            ("jsrl_curriculum", "jump-start RL, curriculum"),
            ("jsrl_random", "jump-start RL, random horizon"),
            ("residual", "residual RL"),
        ):
            exps.append(
                ExperimentConfig(
                    name=f"peer_{peer}_{tag}",
                    switch="none",
                    peer=PeerSettings(peer),
                    task_options={"reward": reward, "epsilon": eps},
                    description=f"{label}, {reward}, eps={eps:g}",
                )
            )
    exps.append(
        ExperimentConfig(
            name="q_switch_dense_eps02",
            switch="q",
            task_options={"reward": "dense", "epsilon": 0.2},
            description="Q switch (switch target, twin-critic min), dense, eps=0.2",
            **DEFAULT_Q_SWITCH,
        )
    )
    exps.append(
        ExperimentConfig(
            name="q_switch_plain_dense_eps02",
            switch="q",
            task_options={"reward": "dense", "epsilon": 0.2},
            description="Q switch, paper's plain rule, dense, eps=0.2",
            **PAPER_Q_SWITCH,
        )
    )
    return {e.name: e for e in exps}


PEER_EXPERIMENTS: dict[str, ExperimentConfig] = _build_peers()
"""The peers' experiments; the ``peers`` profile covers them (the shipped arms they are compared with are in ``reduced``)."""


def _build_own_system() -> dict[str, ExperimentConfig]:
    """The library's defaults against the paper's readings on a system this package did not design: Gymnasium's
    Pendulum-v1 with a torque-limited PD controller (``shadowrl.tasks.pendulum``; the ``own_system`` profile)."""
    arms = (
        ("q_switch", "q", {**DEFAULT_Q_SWITCH}, "Q switch, the package's default rule"),
        ("q_switch_plain", "q", {**PAPER_Q_SWITCH}, "Q switch, the paper's plain rule"),
        ("agent_decision_td3", "agent", {"algo": "td3", "decision_gradient": "inverting_linear"}, "agent decision, TD3, bounded decision"),
        (
            "agent_decision_ddpg_twin",
            "agent",
            {"n_critics": 2, "decision_gradient": "inverting_linear"},
            "agent decision, DDPG with twin critics, bounded decision",
        ),
        ("agent_decision_paper", "agent", {}, "agent decision, the paper's reading (DDPG, tanh decision)"),
        ("agent_only", "none", {}, "pi^a only (same prefix)"),
    )
    return {
        f"pendulum_{tag}": _flat(name=f"pendulum_{tag}", task="pendulum", switch=switch, description=f"{label}, Pendulum + PD", **fields)
        for tag, switch, fields, label in arms
    }


OWN_SYSTEM_EXPERIMENTS: dict[str, ExperimentConfig] = _build_own_system()


def _build_mountain_car() -> dict[str, ExperimentConfig]:
    """Today's defaults on the further system of issue 39, picked here and tuned by nobody here: Gymnasium's
    MountainCarContinuous-v0 with the energy-pumping controller (``shadowrl.tasks.mountain_car``; profile ``mountain_car``)."""
    arms = (
        ("q_switch", "q", {**DEFAULT_Q_SWITCH}, "Q switch, the package's default rule"),
        (
            "agent_decision",
            "agent",
            {"n_critics": 2, "decision_gradient": "inverting_linear"},
            "agent decision, the default form (AgentDecisionDDPG)",
        ),
        ("agent_only", "none", {}, "pi^a only (same prefix)"),
    )
    return {
        f"mountain_car_{tag}": _flat(
            name=f"mountain_car_{tag}", task="mountain_car", switch=switch, description=f"{label}, Mountain Car + energy pumping", **fields
        )
        for tag, switch, fields, label in arms
    }


MOUNTAIN_CAR_EXPERIMENTS: dict[str, ExperimentConfig] = _build_mountain_car()
"""Mountain Car with the energy-pumping controller: the ``mountain_car`` profile feeds the do-no-harm table."""


def _build_cstr() -> dict[str, ExperimentConfig]:
    """pc-gym's CSTR with decision 0046's PI (``shadowrl.tasks.cstr``, the optional extra ``shadowrl[cstr]``): the
    default Q rule, the arm the earned-control candidates change."""
    return {
        "cstr_q_switch": _flat(
            name="cstr_q_switch",
            task="cstr",
            switch="q",
            save_model=True,
            description="Q switch, the package's default rule, CSTR + PI",
            **DEFAULT_Q_SWITCH,
        )
    }


LUNAR_TD3 = {
    "algo": "td3",
    "gamma": 0.98,
    "buffer_size": 200_000,
    "learning_starts": 10_000,
    "action_noise": 0.1,
    "train_freq": 1,
    "train_freq_unit": "episode",
    "gradient_steps": -1,
    "learning_rate": 1e-3,
}
"""TD3 as rl-baselines3-zoo tunes it for LunarLanderContinuous (hyperparams/td3.yml): settings chosen outside this
package, so none is picked on the seeds that are shown. The networks and the budget come from the profile
(decision 0021 (docs/decisions/0021-lunar-lander.md))."""
LUNAR_CALM = {"enable_wind": False}


LUNAR_FIX_CANDIDATES: dict[str, tuple[str, dict[str, Any], str]] = {
    "lunar_calm_q_switch_agree": ("lunar_calm_q_switch", {"q_reduction": "agree"}, "both critics must agree"),
    "lunar_calm_q_switch_margin": ("lunar_calm_q_switch", {"q_margin": 14.16}, "margin 5 % of π^b's return"),
    "lunar_calm_agent_decision_lam": ("lunar_calm_agent_decision", {"lam": 2.79}, "λ = 2.79, reach-avoid's λ = 2 in units of π^b's return"),
    "lunar_calm_agent_decision_start_baseline": ("lunar_calm_agent_decision", {"decision_init": "baseline"}, "the decision starts on the baseline"),
}
"""The fix candidates of the calm choice runs, in the order decision 0024 (docs/decisions/0024-lander-choice-runs-and-fix-rule.md) wrote them
before their runs: per candidate, the choice experiment it changes, its one change, and what it is called. Profile
``lunar_fix`` runs them on the choice seeds 0-2. The margin, 14.16, is 5 % of π^b's mean return on the choice test set
(283.1, read from the choice runs' ``eval.csv``); λ = 2.79 is reach-avoid's confirmed λ = 2 times 283.1 / 203.3, π^b's
mean return on the choice test sets of the lander and of reach-avoid's sparse ε = 0.02 experiment.
``tests/test_lunar_lander.py`` holds both numbers to the shipped evaluations."""


DO_NO_HARM_CANDIDATES: dict[str, tuple[dict[str, Any], str]] = {
    "residual": ({"q_residual": 1.0}, "the agent proposes a residual on π^b's action (scale 1, residual RL's), the default Q rule chooses"),
    "lcb": ({"q_reduction": "lcb", "q_k": 1.0, "n_critics": 5}, "5 critics; the agent acts where its mean value minus 1 std beats π^b's mean"),
    "residual_lcb": ({"q_residual": 1.0, "q_reduction": "lcb", "q_k": 1.0, "n_critics": 5}, "the residual proposal under the 5-critic gate"),
    "bc": ({"q_bc": 2.5, "warmup": "learned"}, "TD3+BC's pull (alpha 2.5) towards π^b's action, and π^b until the first update"),
    "calibrated": ({"q_calibrated": 2.0}, "the agent must beat π^b by twice the critic's error on what ran"),
    "capped": ({"q_residual": 0.1}, "the agent proposes π^b's action moved by at most the exploration noise (0.1), the default Q rule chooses"),
    "capped_agree": ({"q_residual": 0.1, "q_reduction": "agree"}, "the capped proposal, handed over only where both critics prefer it"),
    "floor": ({"q_floor": 0.0}, "the agent may act only where the critic is sure, by twice its error, that π^b's continuation loses"),
    "floor_mean": (
        {"q_floor": 0.0, "q_floor_error": "episode"},
        "the floor's gate with the error of the critic's mean over an episode, not of single steps",
    ),
}
"""The do-no-harm candidates of issue 39, in the order decision 0031 (docs/decisions/0031-do-no-harm-by-design.md) wrote them before
their runs: per candidate, its change to the lander's default-rule Q-switch arm (margin 0, π^b in the warm-up) and
what it is called. Profile ``harm_choice`` runs them in both airs on the choice seeds 0-2."""


EARNED_CANDIDATES: dict[str, tuple[dict[str, Any], str]] = {
    "episode_gate": ({"gate": "episode"}, "candidate A: the conservative episode gate over the default Q rule"),
    "risk_handover": ({"gate": "risk"}, "candidate B: the risk-triggered handover over the default Q rule"),
    "gate_risk": ({"gate": "episode_risk"}, "candidate C: the episode gate and the risk-triggered handover"),
    "risk_residual": ({"gate": "risk", "q_residual": 1.0}, "candidate D: the risk-triggered handover over the residual proposal"),
    "evidence_residual": ({"gate": "evidence", "q_residual": 1.0}, "candidate E: the residual proposal once π^b's own flights hold 20 failures"),
}
"""The earned-control candidates of issue 49, in the order decision 0037
(docs/decisions/0037-control-earned-from-returns.md) and decision 0044 (docs/decisions/0044-residual-earned-candidates.md)
wrote them before their runs: per candidate, its change to the lander's default-rule Q-switch arm. Profile
``earned_choice`` runs them in both airs on the choice seeds 0-2."""


def _build_lunar_lander() -> dict[str, ExperimentConfig]:
    """Gymnasium's lunar lander in wind, flown by Gymnasium's heuristic pilot (issue 27): every arm on TD3, and the
    calm-air setting for plain RL and the two shadow arms. The shadow arms keep their final model."""
    arms = (
        ("agent_only", {"switch": "none"}, "pi^a only (same prefix)"),
        # warmup="baseline": π^b acts during TD3's 10^4 random warm-up steps, or the untrained switch hands the system
        # random actions (seed 0, calm air: 146 of 146 warm-up episodes crashed, π^b from the same starts 1; docs/decisions.md)
        ("q_switch", {"switch": "q", "save_model": True, "warmup": "baseline", **DEFAULT_Q_SWITCH}, "Q switch, the package's default rule"),
        (
            "agent_decision",
            {"switch": "agent", "decision_gradient": "inverting_linear", "save_model": True, "warmup": "baseline"},
            "agent decision, TD3, bounded decision (AgentDecisionTD3)",
        ),
        ("residual", {"switch": "none", "peer": "residual"}, "residual RL"),
        # H = 100: the guide hands over before the end in 90 % of its episodes in wind (on training resets 0-99
        # its 10th-percentile episode is 181 steps, its shortest 77); decision 0021 (docs/decisions/0021-lunar-lander.md)
        ("jsrl_curriculum", {"switch": "none", "peer": "jsrl_curriculum", "jsrl_max_horizon": 100}, "jump-start RL, curriculum (H = 100)"),
    )
    exps = {}
    for tag, fields, label in arms:
        name = f"lunar_{tag}"
        exps[name] = _flat(name=name, task="lunar_lander", description=f"{label}, lunar lander in wind", **LUNAR_TD3, **fields)
        if tag in ("agent_only", "q_switch", "agent_decision"):
            calm = f"lunar_calm_{tag}"
            exps[calm] = _flat(
                name=calm, task="lunar_lander", task_options=LUNAR_CALM, description=f"{label}, lunar lander in calm air", **LUNAR_TD3, **fields
            )
    for name, (parent, fields, label) in LUNAR_FIX_CANDIDATES.items():
        exps[name] = exps[parent].replace(name=name, description=f"{exps[parent].description} [candidate: {label}]", **fields)
    for tag, (fields, label) in DO_NO_HARM_CANDIDATES.items():
        for air, parent in (("", "lunar_q_switch"), ("calm_", "lunar_calm_q_switch")):
            name = f"lunar_{air}harm_{tag}"
            exps[name] = exps[parent].replace(name=name, description=f"{exps[parent].description} [do-no-harm candidate: {label}]", **fields)
    for tag, (fields, label) in EARNED_CANDIDATES.items():
        for air, parent in (("", "lunar_q_switch"), ("calm_", "lunar_calm_q_switch")):
            name = f"lunar_{air}earned_{tag}"
            exps[name] = exps[parent].replace(name=name, description=f"{exps[parent].description} [earned control, {label}]", **fields)
    return exps


LUNAR_LANDER_EXPERIMENTS: dict[str, ExperimentConfig] = _build_lunar_lander()
"""The lunar lander in wind (five arms) and in calm air (three): the ``lunar_*`` profiles."""

EARNED_CONFIRM_SYSTEMS: dict[str, str] = {
    "reach": "q_switch_sparse_eps002",
    "pendulum": "pendulum_q_switch",
    "mountain_car": "mountain_car_q_switch",
    "cstr": "cstr_q_switch",
}
"""The systems beyond the lander on which decision 0047 (docs/decisions/0047-candidate-e-confirmation.md) confirms
candidate E, each by the default-rule Q-switch arm that E changes, as on the lander."""


def _build_earned_confirm(parents: dict[str, ExperimentConfig]) -> dict[str, ExperimentConfig]:
    fields, label = EARNED_CANDIDATES["evidence_residual"]
    return {
        f"{system}_earned_evidence_residual": parents[parent].replace(
            name=f"{system}_earned_evidence_residual",
            description=f"{parents[parent].description} [earned control, {label}]",
            save_model=True,
            **fields,
        )
        for system, parent in EARNED_CONFIRM_SYSTEMS.items()
    }


CSTR_EXPERIMENTS: dict[str, ExperimentConfig] = _build_cstr()
EARNED_CONFIRM_EXPERIMENTS: dict[str, ExperimentConfig] = _build_earned_confirm(
    {**EXPERIMENTS, **OWN_SYSTEM_EXPERIMENTS, **MOUNTAIN_CAR_EXPERIMENTS, **CSTR_EXPERIMENTS}
)
"""Candidate E on reach-avoid, Pendulum, Mountain Car and the CSTR: profile ``earned_confirm`` with the lander's."""
ALL_EXPERIMENTS: dict[str, ExperimentConfig] = {
    **EXPERIMENTS,
    **PEER_EXPERIMENTS,
    **OWN_SYSTEM_EXPERIMENTS,
    **LUNAR_LANDER_EXPERIMENTS,
    **MOUNTAIN_CAR_EXPERIMENTS,
    **CSTR_EXPERIMENTS,
    **EARNED_CONFIRM_EXPERIMENTS,
}

FIGURES: dict[str, tuple[str, ...]] = {
    "fig2_agent_only": tuple(n for n in EXPERIMENTS if n.startswith("agent_only_")),
    "fig3_agent_decision": (
        "agent_decision_dense_eps02",
        "agent_decision_sparse_eps002_lam2",
        "agent_only_dense_eps02",
        "agent_decision_sparse_eps002",
    ),
    "lambda_sweep": tuple(_lam_name(lam) for lam in LAMBDA_SWEEP),
    "fig4_q_switch": ("q_switch_sparse_eps002", "q_switch_plain_sparse_eps002", "agent_only_sparse_eps002", "agent_decision_sparse_eps002_lam2"),
    "fig5_heatmap": (HEATMAP_EXPERIMENT,),
    "regret": (
        "q_switch_sparse_eps002",
        "q_switch_plain_sparse_eps002",
        "agent_decision_sparse_eps002_lam2",
        "agent_decision_sparse_eps002",
        "agent_decision_dense_eps02",
        "agent_only_sparse_eps002",
        "agent_only_dense_eps02",
    ),
}
"""Which experiments each figure needs."""


def lambda_experiment(lam: float) -> str:
    return _lam_name(lam)


def get(name: str) -> ExperimentConfig:
    try:
        return ALL_EXPERIMENTS[name]
    except KeyError:
        raise ValueError(f"unknown experiment {name!r}; known: {', '.join(ALL_EXPERIMENTS)}") from None
