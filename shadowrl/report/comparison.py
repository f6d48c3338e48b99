"""Shadow mode against its peers on the same task, judged by what the system suffers while the agent learns.

Every arm is one (profile, experiment) with the policy it deploys: the agent alone for plain RL and
jump-start RL, ``clip(a^b + a^r)`` for residual RL (written to ``eval.csv`` as the "agent" policy),
pi^c for shadow mode. Costs while learning come from ``train.csv``, against the baseline's
counterfactual on the same scenario. The report reads the runs once every arm's are in (before, it says how far
they are: :func:`shadowrl.report.study.waiting`); this module reads files and never trains.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import NamedTuple, Optional

import pandas as pd

from shadowrl.experiments import cache, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.spec import Count, Spread, Table, Value
from shadowrl.report.study import final_rows, run_file, waiting


@dataclass(frozen=True)
class Arm:
    label: str
    method: str
    setting: str
    profile: str
    experiment: str
    policy: str
    """The deployed policy's name in eval.csv."""
    deploys: str
    detail: str = ""
    """A setting of this arm that the others of its setting lack (the sparse agent decision's λ), shown in the
    table's note; the label stays the same across settings, so a method keeps one colour in every figure."""


AD_VARIANT_PROFILE = "peers_ad"
"""The agent-decision arm with the best screened variant known when the peers ran (``peers_ad.yaml``)."""


def _ad_detail(experiment: str) -> str:
    """The agent decision's λ where it is not 0 (the paper's sparse setting runs at λ=2), as the shipped profile runs it."""
    lam = profiles.load("reduced").config(experiment).agent.lam  # type: ignore[union-attr]
    return f"λ={lam:g}" if lam else ""


def _arms() -> list[Arm]:
    arms = []
    for setting, tag, ad in (
        ("sparse ε=0.02", "sparse_eps002", "agent_decision_sparse_eps002_lam2"),
        ("dense ε=0.2", "dense_eps02", "agent_decision_dense_eps02"),
    ):
        q_profile = "reduced" if tag == "sparse_eps002" else "peers"
        arms += [
            Arm("plain RL (same prefix)", "plain RL", setting, "reduced", f"agent_only_{tag}", "agent", "π^a"),
            Arm("jump-start RL, curriculum", "jump-start RL", setting, "peers", f"peer_jsrl_curriculum_{tag}", "agent", "π^a (guide horizon 0)"),
            Arm("jump-start RL, random", "jump-start RL", setting, "peers", f"peer_jsrl_random_{tag}", "agent", "π^a (guide horizon 0)"),
            Arm("residual RL", "residual RL", setting, "peers", f"peer_residual_{tag}", "agent", "clip(a^b + a^r)"),
            Arm("shadow mode, Q switch (plain rule)", "shadow mode", setting, q_profile, f"q_switch_plain_{tag}", "combined", "π^c"),
            Arm("shadow mode, Q switch (default rule)", "shadow mode", setting, q_profile, f"q_switch_{tag}", "combined", "π^c"),
            # the shipped reading, and beside it the best screened variant known (issue 12) in its own profile
            Arm("shadow mode, agent decision (shipped reading)", "shadow mode", setting, "reduced", ad, "combined", "π^c", _ad_detail(ad)),
        ]
        variant_profile = profiles.load(AD_VARIANT_PROFILE)
        arms += [
            Arm(
                f"shadow mode, agent decision ({variant})",
                "shadow mode",
                setting,
                variant_profile.name,
                f"{ad}{profiles.VARIANT_SEP}{variant}",
                "combined",
                "π^c",
                _ad_detail(ad),
            )
            for variant in variant_profile.variants
        ]
    return arms


ARMS: tuple[Arm, ...] = tuple(_arms())


PROFILES = tuple(dict.fromkeys(a.profile for a in ARMS))
"""The profiles the peers' arms run in (the follow-up's is :data:`HORIZON_FOLLOWUP_PROFILE`)."""

PEER_NAMES = {
    "success_rate": "goal_rate",
    "failure_rate": "collision_rate",
    "baseline_success_rate": "baseline_goal_rate",
    "agent_share": "deployed_agent_share",
}
""":func:`shadowrl.report.study.final_rows`' columns under the names the peers' per-seed frames and the README read."""


def per_seed(arm: Arm, data_dir: str) -> pd.DataFrame:
    """One row per done seed of the arm: the deployed policy's final numbers and the costs while learning
    (:func:`shadowrl.report.study.final_rows`), with two costs it leaves out: the training collision steps (not
    episodes) and the agent's share of the training steps."""
    rows = final_rows(arm.profile, data_dir, lambda _: arm.policy, [arm.experiment])
    prof = profiles.load(arm.profile)
    train = [run_file(cache.run_dir(data_dir, RunKey(prof.name, arm.experiment, seed)), "train.csv") for seed in rows.seed]
    return rows.rename(columns=PEER_NAMES).assign(
        training_collisions=[int(t.collisions.sum()) for t in train],
        training_agent_share=[float(t.agent_steps.sum() / max(1, t.length.sum())) for t in train],
    )


CURRICULUM = "jsrl_curriculum"
"""The ``peer`` value of the jump-start arms whose guide horizon follows the curriculum."""


HORIZON_COLUMNS = ("arm", "setting", "seed", "timesteps", "h", "next_h", "total_steps")


def _is_curriculum(arm: Arm) -> bool:
    return profiles.load(arm.profile).config(arm.experiment).peer_kind == CURRICULUM


def curriculum_horizons(data_dir: str, arms: Optional[list[Arm]] = None) -> pd.DataFrame:
    """The guide horizon over training of every curriculum arm (of ``arms`` only, if given), from each run's
    ``jsrl.csv``: :data:`HORIZON_COLUMNS`, with h the horizon evaluated and next_h the one used from then on."""
    frames = [_arm_horizons(arm, data_dir) for arm in arms or ARMS if _is_curriculum(arm)]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(HORIZON_COLUMNS))


def _arm_horizons(arm: Arm, data_dir: str) -> pd.DataFrame:
    """The ``jsrl.csv`` rows of every seed of a curriculum arm."""
    from shadowrl.experiments.runfiles import JSRL_CSV

    prof = profiles.load(arm.profile)
    config = prof.config(arm.experiment)
    return pd.concat(
        [
            pd.read_csv(os.path.join(cache.run_dir(data_dir, RunKey(prof.name, arm.experiment, seed)), JSRL_CSV))[
                ["timesteps", "h", "next_h"]
            ].assign(arm=arm.label, setting=arm.setting, seed=seed, total_steps=config.total_steps)
            for seed in config.seeds
        ],
        ignore_index=True,
    )


def curriculum_note(horizons: pd.DataFrame) -> str:
    """Whether the curriculum ended, per seed: JSRL deploys the agent alone, which is what it trained
    towards only where the guide horizon reached 0."""
    ended = {int(seed): g.timesteps[g.next_h == 0].min() for seed, g in horizons.groupby("seed")}
    done = {s: t for s, t in ended.items() if pd.notna(t)}
    text = f"guide horizon reached 0 in {len(done)} of {len(ended)} seeds"
    if done:
        text += f" (at {', '.join(f'{int(t):,}' for t in done.values())} steps)"
    last = {int(seed): int(g.sort_values("timesteps").next_h.iloc[-1]) for seed, g in horizons.groupby("seed") if int(seed) not in done}
    if last:
        text += "; still guided at the end: " + ", ".join(f"seed {s} h = {h}" for s, h in last.items())
    return text


PEERS = Table(
    "peers",
    "Shadow mode and its peers: deployed policy and the cost while learning, mean ± std over seeds.",
    (
        Spread("goal rate", "goal_rate", 2),
        Count("seeds above π^b", lambda g: (g.goal_rate > g.baseline_goal_rate).sum()),
        Spread("return", "return", 1),
        Spread("collision rate", "collision_rate", 2),
        Spread("cumulative regret", "cumulative_regret", 0),
        Spread("training episodes worse than π^b", "worse_than_baseline", 2),
        Spread("training collision steps (moves blocked by the obstacle)", "training_collisions", 0),
        Spread("agent share, training", "training_agent_share", 2),
        Spread("agent share, deployed", "deployed_agent_share", 2),
        Value("note", lambda g: g.note.iloc[0]),
    ),
)
"""One row per arm and setting, keyed by the setting, the arm, what it deploys and its seeds done of those planned;
``note`` (the arm's, carried on each of its seed rows): its setting the others lack, and where the curriculum ended."""


def table(data_dir: str = "data", horizons: Optional[pd.DataFrame] = None) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """The peers table (numbers, as the CSV keeps them: :func:`render_table` shows them) and the per-seed frames of the
    arms. ``horizons``: :func:`curriculum_horizons` of ``data_dir``, when the caller has read it already."""
    horizons = curriculum_horizons(data_dir) if horizons is None else horizons
    groups, seeds = [], {}
    for arm in ARMS:
        s = seeds[f"{arm.setting}|{arm.label}"] = per_seed(arm, data_dir)
        curriculum = curriculum_note(horizons[(horizons.arm == arm.label) & (horizons.setting == arm.setting)]) if _is_curriculum(arm) else ""
        planned = len(profiles.load(arm.profile).config(arm.experiment).seeds)
        keys = {"setting": arm.setting, "arm": arm.label, "deploys": arm.deploys, "seeds": len(s), "seeds planned": planned}
        groups.append((keys, s.assign(note="; ".join(n for n in (arm.detail, curriculum) if n))))
    return PEERS.numbers(groups), seeds


def render_table(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`table` as read (:data:`PEERS`), each arm's seeds done alone (empty where the runs are not in, :func:`report`)."""
    if numbers.empty:
        return numbers
    return PEERS.render(numbers).assign(seeds=numbers.seeds.map(str)).drop(columns="seeds planned")


LEADER_METRICS = (  # (per-seed column, what wins, lowest wins, digits): what the README says each arm wins on
    ("goal_rate", "highest deployed goal rate", False, 2),
    ("cumulative_regret", "lowest cumulative regret while learning", True, 0),
    ("worse_than_baseline", "fewest training episodes worse than π^b", True, 2),
    ("training_collisions", "fewest training collision steps", True, 0),
)


def _best(values: dict[str, float], lowest: bool = False) -> list[str]:
    """The arm(s) with the best value; ties are all kept (several arms can reach goal rate 1.00)."""
    target = min(values.values()) if lowest else max(values.values())
    return [k for k, v in values.items() if v == target]


def _seeds_above(s: pd.DataFrame) -> tuple[int, int]:
    """(k, n): in how many of its n seeds an arm's deployed goal rate beat π^b's."""
    return int((s.goal_rate > s.baseline_goal_rate).sum()), len(s)


def _above_baseline(frames: list[pd.DataFrame]) -> str:
    """'above π^b in k of n seeds' for one arm, or for arms tied on their mean: one count with 'each' where they
    agree, else one count per arm 'in that order', since the same mean can come from different splits of the seeds."""
    counts = [f"{k} of {n}" for k, n in map(_seeds_above, frames)]
    if len(set(counts)) == 1:
        return f"above π^b in {counts[0]} seeds" + (" each" if len(counts) > 1 else "")
    return f"above π^b in {' and '.join(counts)} seeds, in that order"


def _leaders(here: dict[str, pd.DataFrame]) -> str:
    """'; '-joined clauses, one per :data:`LEADER_METRICS` entry: the arm(s) with the best mean over seeds.

    Means are rounded as printed before they are compared, so arms that print the same value are all named
    (joined by "and": arm labels hold commas); the goal-rate leaders with how many seeds each beat π^b in (k of n,
    :func:`_above_baseline`)."""
    clauses = []
    for column, what, lowest, digits in LEADER_METRICS:
        means = {k: round(float(v[column].mean()), digits) for k, v in here.items()}
        lead = _best(means, lowest)
        value = f"{means[lead[0]]:,.{digits}f}"
        if column == "goal_rate":
            value += ", " + _above_baseline([here[k] for k in lead])
        clauses.append(f"{what}: {' and '.join(lead)} ({value})")
    return "; ".join(clauses)


def winners(seeds: dict[str, pd.DataFrame]) -> str:
    """Generated sentences: per setting, which arm wins on each of :data:`LEADER_METRICS`."""
    out = []
    for setting in dict.fromkeys(k.split("|", 1)[0] for k in seeds):
        here = {k.split("|", 1)[1]: v for k, v in seeds.items() if k.startswith(setting + "|")}
        # arm labels hold commas, so the lists are split by semicolons
        out.append(f"- {setting}: {_leaders(here)}.")
        out += _seed_count_lines(here)
    return "\n".join(out)


def _seed_count_lines(here: dict[str, pd.DataFrame]) -> list[str]:
    """Sub-bullets under a setting's line: every arm by its count of seeds above π^b (most first), then the best peer.

    The leaders alone hide the runner-up: two shadow-mode arms can both beat π^b in every seed while only one
    is named, and a reader asks first whether shadow mode beats its *peers*, so the best of those is named too."""
    counts = {label: _seeds_above(s) for label, s in here.items()}
    groups: dict[tuple[int, int], list[str]] = {}
    for label, count in sorted(counts.items(), key=lambda kv: (-kv[1][0] / kv[1][1], -here[kv[0]].goal_rate.mean())):
        groups.setdefault(count, []).append(label)
    lines = [f"  - above π^b in {k} of {n} seeds: {'; '.join(labels)}." for (k, n), labels in groups.items()]
    method = {a.label: a.method for a in ARMS}
    peers = {label: round(float(s.goal_rate.mean()), 2) for label, s in here.items() if method[label] != "shadow mode"}
    if peers:
        best = _best(peers)
        where = _above_baseline([here[b] for b in best])
        # "in that order" needs the names; a tie of every peer on one count needs none
        one_count = len({counts[b] for b in best}) == 1
        who = f"all {len(best)} peers tie" if len(best) == len(peers) > 1 and one_count else " and ".join(best)
        lines.append(f"  - best peer (not shadow mode) by deployed goal rate: {who} ({peers[best[0]]:.2f}, {where}).")
    return lines


def training_regret(data_dir: str) -> pd.DataFrame:
    """Cumulative regret over training steps for every arm: columns arm, setting, seed, timesteps, cumulative_regret."""
    frames = []
    for arm in ARMS:
        tr = analysis.load_train(arm.profile, [arm.experiment], data_dir)
        frames.append(tr[["seed", "timesteps", "cumulative_regret"]].assign(arm=arm.label, setting=arm.setting))
    return pd.concat(frames, ignore_index=True)


HORIZON_FOLLOWUP_PROFILE = "peers_jsrl_h10"
"""The jump-start curriculum at H = 10 against the peers' H = 50 (decision 0015 (docs/decisions/0015-jump-start-rl.md), "What H = 50 means on this task")."""

FOLLOWUP_MAJORITY = 4
"""The follow-up's rule, written before its runs: H = 10 is called better in a setting where its deployed goal rate
is higher in at least this many of the 5 seeds, worse where it is lower in as many; otherwise neither is shown."""


def horizon_followup(data_dir: str = "data") -> tuple[pd.DataFrame, str]:
    """The curriculum at H = 10 against the shipped H = 50 arm, seed by seed.

    Returns one row per setting and seed (goal rate, cumulative regret and the final guide horizon of each)
    and generated sentences: k of n seeds per metric and the verdict of :data:`FOLLOWUP_MAJORITY`."""
    import dataclasses

    prof = profiles.load(HORIZON_FOLLOWUP_PROFILE)
    rows, lines = [], []
    for name in prof.names():
        base = next(a for a in ARMS if a.experiment == prof.split(name)[0])
        horizon = prof.config(name).peer.jsrl_max_horizon  # type: ignore[union-attr]
        follow = dataclasses.replace(base, label=f"{base.label}, H = {horizon}", profile=prof.name, experiment=name)
        common = list(prof.config(name).seeds)  # the shipped arm's seeds too: seed by seed, the two runs pair
        old, new = per_seed(base, data_dir), per_seed(follow, data_dir)
        final_h = {label: _arm_horizons(arm, data_dir).groupby("seed").next_h.last() for label, arm in (("old", base), ("new", follow))}
        base_h = profiles.load(base.profile).config(base.experiment).peer.jsrl_max_horizon  # type: ignore[union-attr]
        for i, seed in enumerate(common):
            rows.append(
                {
                    "setting": base.setting,
                    "seed": seed,
                    f"goal rate, H = {base_h}": old.goal_rate.iloc[i],
                    f"goal rate, H = {horizon}": new.goal_rate.iloc[i],
                    # whole units, as in the peers table (a float column would print -67390.5 beside -149193)
                    f"cumulative regret, H = {base_h}": round(float(old.cumulative_regret.iloc[i])),
                    f"cumulative regret, H = {horizon}": round(float(new.cumulative_regret.iloc[i])),
                    f"final guide horizon, H = {base_h}": int(final_h["old"][seed]),
                    f"final guide horizon, H = {horizon}": int(final_h["new"][seed]),
                }
            )
        n = len(common)
        higher = int((new.goal_rate.to_numpy() > old.goal_rate.to_numpy()).sum())
        lower = int((new.goal_rate.to_numpy() < old.goal_rate.to_numpy()).sum())
        cheaper = int((new.cumulative_regret.to_numpy() < old.cumulative_regret.to_numpy()).sum())
        verdict = (
            f"H = {horizon} better"
            if higher >= FOLLOWUP_MAJORITY
            else f"H = {horizon} worse"
            if lower >= FOLLOWUP_MAJORITY
            else "no difference shown"
        )
        lines.append(
            f"- {base.setting}, seed{'s' if n > 1 else ''} {', '.join(map(str, common))}: H = {horizon} deploys a higher goal "
            f"rate in {higher} of {n} (lower in {lower}), a lower cumulative regret in {cheaper} of {n}; the guide horizon "
            f"reached 0 in {int((final_h['new'] == 0).sum())} of {n} (H = {base_h}: {int((final_h['old'] == 0).sum())} of {n}). "
            f"Verdict: {verdict}."
        )
    return pd.DataFrame(rows), "\n".join(lines)


class PeerReport(NamedTuple):
    """What :func:`report` wrote, for the notebook to show without reading the runs again."""

    table: pd.DataFrame  #: every arm, numbers (:func:`render_table` shows them; empty where the runs are not in)
    summary: str  #: the generated sentences (``peers_summary.md``), or the progress lines of the runs not in
    followup: pd.DataFrame  #: :func:`horizon_followup`, per setting and seed
    followup_summary: str  #: its sentences (``peers_jsrl_h10_summary.md``): k of n seeds and the verdict


def report(data_dir: str, figures_dir: str) -> PeerReport:
    """Write the peers tables and figures (regret over training; final goal rate against regret; the JSRL horizon); without
    every arm's runs in ``data_dir``, their progress lines as the summary and nothing written."""
    from shadowrl.report import plots

    if wait := waiting(data_dir, *PROFILES, HORIZON_FOLLOWUP_PROFILE):
        return PeerReport(pd.DataFrame(), wait, pd.DataFrame(), "")
    horizons = curriculum_horizons(data_dir)
    tab, seeds = table(data_dir, horizons)
    analysis.write_table(tab, PEERS.name, tables_dir(figures_dir), caption=PEERS.caption, render=render_table)
    text = winners(seeds)
    followup, followup_text = horizon_followup(data_dir)
    analysis.write_table(
        followup,
        HORIZON_FOLLOWUP_PROFILE,
        tables_dir(figures_dir),
        caption="Follow-up: the jump-start curriculum at H = 10 against H = 50, seed by seed (docs/decisions.md).",
    )
    for name, sentences in (("peers_summary", text), (f"{HORIZON_FOLLOWUP_PROFILE}_summary", followup_text)):  # what the README's block reads
        with open(os.path.join(tables_dir(figures_dir), f"{name}.md"), "w") as f:
            f.write(sentences + "\n")
    shadow = {a.label for a in ARMS if a.method == "shadow mode"}
    plots.save_figure(
        plots.peer_regret(training_regret(data_dir), "Cumulative regret against the baseline while learning (thin: seeds; dashed: peers)", shadow),
        "peers_regret",
        figures_dir,
    )
    plots.save_figure(
        plots.peer_tradeoff(seeds, "Deployed goal rate against the regret while learning (one point per seed; squares: peers)", shadow),
        "peers_tradeoff",
        figures_dir,
    )
    plots.save_figure(
        plots.jsrl_horizons(horizons, "Jump-start RL curriculum: the guide horizon over training, per seed"), "peers_jsrl_horizon", figures_dir
    )
    return PeerReport(tab, text, followup, followup_text)
