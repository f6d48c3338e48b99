"""Shadow mode against its peers on the same task, judged by what the system suffers while the agent learns.

Every arm is one (profile, experiment) with the policy it deploys: the agent alone for plain RL and
jump-start RL, ``clip(a^b + a^r)`` for residual RL (written to ``eval.csv`` as the "agent" policy),
pi^c for shadow mode. Costs while learning come from ``train.csv``, against the baseline's
counterfactual on the same scenario. The report reads the runs once every arm's are in (before, it says how far
they are: :func:`shadowrl.report.study.waiting`); this module reads files and never trains.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Iterator, NamedTuple, Optional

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
SETTINGS = (
    ("sparse ε=0.02", "sparse_eps002", "agent_decision_sparse_eps002_lam2", "reduced"),
    ("dense ε=0.2", "dense_eps02", "agent_decision_dense_eps02", "peers"),
)
"""Per setting: its name, its experiments' tag, its agent-decision experiment and the profile of its Q-switch arms."""
KINDS = (  # label, method, profile, experiment, deployed policy, what it deploys; {q}, {tag}, {ad}: the setting's
    ("plain RL (same prefix)", "plain RL", "reduced", "agent_only_{tag}", "agent", "π^a"),
    ("jump-start RL, curriculum", "jump-start RL", "peers", "peer_jsrl_curriculum_{tag}", "agent", "π^a (guide horizon 0)"),
    ("jump-start RL, random", "jump-start RL", "peers", "peer_jsrl_random_{tag}", "agent", "π^a (guide horizon 0)"),
    ("residual RL", "residual RL", "peers", "peer_residual_{tag}", "agent", "clip(a^b + a^r)"),
    ("shadow mode, Q switch (plain rule)", "shadow mode", "{q}", "q_switch_plain_{tag}", "combined", "π^c"),
    ("shadow mode, Q switch (default rule)", "shadow mode", "{q}", "q_switch_{tag}", "combined", "π^c"),
    # the shipped reading, and beside it the best screened variants known (issue 12) in their own profile
    ("shadow mode, agent decision (shipped reading)", "shadow mode", "reduced", "{ad}", "combined", "π^c"),
    *(
        (f"shadow mode, agent decision ({v})", "shadow mode", AD_VARIANT_PROFILE, f"{{ad}}{profiles.VARIANT_SEP}{v}", "combined", "π^c")
        for v in profiles.load(AD_VARIANT_PROFILE).variants
    ),
)


def _arms() -> Iterator[Arm]:
    for setting, tag, ad, q in SETTINGS:
        lam = profiles.load("reduced").config(ad).agent.lam  # type: ignore[union-attr]
        for label, method, profile, experiment, policy, deploys in KINDS:
            # the agent decision's λ where it is not 0 (the paper's sparse setting runs at λ=2), as the shipped profile runs it
            detail = f"λ={lam:g}" if lam and experiment.startswith("{ad}") else ""
            yield Arm(label, method, setting, profile.format(q=q), experiment.format(tag=tag, ad=ad), policy, deploys, detail)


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


HORIZON_COLUMNS = ("arm", "setting", "seed", "timesteps", "h", "next_h", "total_steps")


def _is_curriculum(arm: Arm) -> bool:
    return profiles.load(arm.profile).config(arm.experiment).peer_kind == "jsrl_curriculum"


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
    folders = {seed: cache.run_dir(data_dir, RunKey(prof.name, arm.experiment, seed)) for seed in config.seeds}
    extra = {"arm": arm.label, "setting": arm.setting, "total_steps": config.total_steps}
    frames = [pd.read_csv(os.path.join(f, JSRL_CSV))[["timesteps", "h", "next_h"]].assign(seed=s, **extra) for s, f in folders.items()]
    return pd.concat(frames, ignore_index=True)[list(HORIZON_COLUMNS)]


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
        Value("seeds", len, shown=lambda r: str(int(r.seeds))),
        Value("seeds planned", lambda g: g.planned.iloc[0]),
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
    hidden=("seeds planned",),
)
"""One row per arm and setting, keyed by the setting, the arm and what it deploys; ``planned`` and ``note`` (the arm's,
carried on each of its seed rows): the seeds its profile plans, its setting the others lack and where the curriculum
ended. The seeds done stand alone as read (empty where the runs are not in)."""
render_table = PEERS.render


def table(data_dir: str = "data", horizons: Optional[pd.DataFrame] = None) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """The peers table (numbers, as the CSV keeps them) and the per-seed frames of the arms, by "setting|label".
    ``horizons``: :func:`curriculum_horizons` of ``data_dir``, when the caller has read it already."""
    horizons = curriculum_horizons(data_dir) if horizons is None else horizons
    groups, seeds = [], {}
    for arm in ARMS:
        s = seeds[f"{arm.setting}|{arm.label}"] = per_seed(arm, data_dir)
        curriculum = curriculum_note(horizons[(horizons.arm == arm.label) & (horizons.setting == arm.setting)]) if _is_curriculum(arm) else ""
        planned = len(profiles.load(arm.profile).config(arm.experiment).seeds)
        note = "; ".join(n for n in (arm.detail, curriculum) if n)
        groups.append(({"setting": arm.setting, "arm": arm.label, "deploys": arm.deploys}, s.assign(planned=planned, note=note)))
    return PEERS.numbers(groups), seeds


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


def winners(seeds: dict[str, pd.DataFrame]) -> str:
    """Generated sentences, per setting: the arm(s) with the best mean over seeds on each of :data:`LEADER_METRICS`
    (means rounded as printed before they are compared, so arms that print the same value are all named, joined by
    "and": arm labels hold commas, so lists are split by semicolons), the goal-rate leaders with their seeds above π^b;
    then every arm by its count of seeds above π^b (most first), and the best peer.

    The leaders alone hide the runner-up: two shadow-mode arms can both beat π^b in every seed while only one
    is named, and a reader asks first whether shadow mode beats its *peers*, so the best of those is named too."""
    method = {a.label: a.method for a in ARMS}
    out = []
    for setting in dict.fromkeys(k.split("|", 1)[0] for k in seeds):
        here = {k.split("|", 1)[1]: v for k, v in seeds.items() if k.startswith(setting + "|")}
        clauses = []
        for column, what, lowest, digits in LEADER_METRICS:
            means = {k: round(float(v[column].mean()), digits) for k, v in here.items()}
            lead = _best(means, lowest)
            value = f"{means[lead[0]]:,.{digits}f}" + (", " + _above_baseline([here[k] for k in lead]) if column == "goal_rate" else "")
            clauses.append(f"{what}: {' and '.join(lead)} ({value})")
        out.append(f"- {setting}: {'; '.join(clauses)}.")
        counts = {label: _seeds_above(s) for label, s in here.items()}
        groups: dict[tuple[int, int], list[str]] = {}
        for label, count in sorted(counts.items(), key=lambda kv: (-kv[1][0] / kv[1][1], -here[kv[0]].goal_rate.mean())):
            groups.setdefault(count, []).append(label)
        out += [f"  - above π^b in {k} of {n} seeds: {'; '.join(labels)}." for (k, n), labels in groups.items()]
        peers = {label: round(float(s.goal_rate.mean()), 2) for label, s in here.items() if method[label] != "shadow mode"}
        if peers:
            best = _best(peers)
            # "in that order" needs the names; a tie of every peer on one count needs none
            one_count = len({counts[b] for b in best}) == 1
            who = f"all {len(best)} peers tie" if len(best) == len(peers) > 1 and one_count else " and ".join(best)
            out.append(
                f"  - best peer (not shadow mode) by deployed goal rate: {who} ({peers[best[0]]:.2f}, {_above_baseline([here[b] for b in best])})."
            )
    return "\n".join(out)


HORIZON_FOLLOWUP_PROFILE = "peers_jsrl_h10"
"""The jump-start curriculum at H = 10 against the peers' H = 50 (decision 0015 (docs/decisions/0015-jump-start-rl.md), "What H = 50 means on this task")."""

FOLLOWUP_MAJORITY = 4
"""The follow-up's rule, written before its runs: H = 10 is called better in a setting where its deployed goal rate
is higher in at least this many of the 5 seeds, worse where it is lower in as many; otherwise neither is shown."""


def horizon_followup(data_dir: str = "data") -> tuple[pd.DataFrame, str]:
    """The curriculum at H = 10 against the shipped H = 50 arm, seed by seed (both profiles' seeds, so the runs pair):
    one row per setting and seed (goal rate, cumulative regret and the final guide horizon of each), and generated
    sentences: k of n seeds per metric and the verdict of :data:`FOLLOWUP_MAJORITY`."""
    prof = profiles.load(HORIZON_FOLLOWUP_PROFILE)
    frames, lines = [], []
    for name in prof.names():
        base = next(a for a in ARMS if a.experiment == prof.split(name)[0])
        new_h, old_h = (profiles.load(p).config(e).peer.jsrl_max_horizon for p, e in ((prof.name, name), (base.profile, base.experiment)))  # type: ignore[union-attr]
        follow = dataclasses.replace(base, label=f"{base.label}, H = {new_h}", profile=prof.name, experiment=name)
        seeds = list(prof.config(name).seeds)
        old, new = per_seed(base, data_dir), per_seed(follow, data_dir)
        final_h = {arm.profile: _arm_horizons(arm, data_dir).groupby("seed").next_h.last()[seeds] for arm in (base, follow)}
        pairs = {  # whole units of regret, as in the peers table (a float column would print -67390.5 beside -149193)
            "goal rate": (old.goal_rate.to_numpy(), new.goal_rate.to_numpy()),
            "cumulative regret": (old.cumulative_regret.round().to_numpy().astype(int), new.cumulative_regret.round().to_numpy().astype(int)),
            "final guide horizon": (final_h[base.profile].to_numpy().astype(int), final_h[prof.name].to_numpy().astype(int)),
        }
        columns = {f"{what}, H = {h}": values for what, pair in pairs.items() for h, values in zip((old_h, new_h), pair)}
        frames.append(pd.DataFrame({"setting": base.setting, "seed": seeds, **columns}))
        higher, lower = (
            int((new.goal_rate.to_numpy() > old.goal_rate.to_numpy()).sum()),
            int((new.goal_rate.to_numpy() < old.goal_rate.to_numpy()).sum()),
        )
        cheaper, n = int((new.cumulative_regret.to_numpy() < old.cumulative_regret.to_numpy()).sum()), len(seeds)
        verdict = (
            f"H = {new_h} better" if higher >= FOLLOWUP_MAJORITY else f"H = {new_h} worse" if lower >= FOLLOWUP_MAJORITY else "no difference shown"
        )
        lines.append(
            f"- {base.setting}, seed{'s' if n > 1 else ''} {', '.join(map(str, seeds))}: H = {new_h} deploys a higher goal "
            f"rate in {higher} of {n} (lower in {lower}), a lower cumulative regret in {cheaper} of {n}; the guide horizon "
            f"reached 0 in {int((final_h[prof.name] == 0).sum())} of {n} (H = {old_h}: {int((final_h[base.profile] == 0).sum())} of {n}). "
            f"Verdict: {verdict}."
        )
    return pd.concat(frames, ignore_index=True), "\n".join(lines)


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
    PEERS.write(tab, figures_dir)
    text = winners(seeds)
    followup, followup_text = horizon_followup(data_dir)
    caption = "Follow-up: the jump-start curriculum at H = 10 against H = 50, seed by seed (docs/decisions.md)."
    analysis.write_table(followup, HORIZON_FOLLOWUP_PROFILE, tables_dir(figures_dir), caption=caption)
    for name, sentences in (("peers_summary", text), (f"{HORIZON_FOLLOWUP_PROFILE}_summary", followup_text)):  # what the README's block reads
        with open(os.path.join(tables_dir(figures_dir), f"{name}.md"), "w") as f:
            f.write(sentences + "\n")
    shadow = {a.label for a in ARMS if a.method == "shadow mode"}
    regret = pd.concat(
        [
            analysis.load_train(a.profile, [a.experiment], data_dir)[["seed", "timesteps", "cumulative_regret"]].assign(
                arm=a.label, setting=a.setting
            )
            for a in ARMS
        ],
        ignore_index=True,
    )
    figures = {
        "peers_regret": plots.peer_regret(regret, "Cumulative regret against the baseline while learning (thin: seeds; dashed: peers)", shadow),
        "peers_tradeoff": plots.peer_tradeoff(
            seeds, "Deployed goal rate against the regret while learning (one point per seed; squares: peers)", shadow
        ),
        "peers_jsrl_horizon": plots.jsrl_horizons(horizons, "Jump-start RL curriculum: the guide horizon over training, per seed"),
    }
    for name, fig in figures.items():
        plots.save_figure(fig, name, figures_dir)
    return PeerReport(tab, text, followup, followup_text)
