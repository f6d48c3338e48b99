"""Shadow mode against its peers on the same task, judged by what the system suffers while the agent learns.

Every arm is one (profile, experiment) with the policy it deploys: the agent alone for plain RL and
jump-start RL, ``clip(a^b + a^r)`` for residual RL (written to ``eval.csv`` as the "agent" policy),
pi^c for shadow mode. Costs while learning come from ``train.csv``, against the baseline's
counterfactual on the same scenario. Arms whose runs are not all done are listed as such: this
module reads files and never trains.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional, Sequence

import pandas as pd

from shadowrl.columns import worse_than_baseline
from shadowrl.experiments import cache, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.report import analysis
from shadowrl.report.study import sweep_command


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


def done_seeds(arm: Arm, data_dir: str) -> list[int]:
    """The seeds of the arm whose runs are done, in the profile's order."""
    prof = profiles.load(arm.profile)
    config = prof.config(arm.experiment)
    return [s for s in config.seeds if cache.status(data_dir, RunKey(prof.name, arm.experiment, s), config) == "done"]


def arm_status(arm: Arm, data_dir: str) -> tuple[int, int]:
    return len(done_seeds(arm, data_dir)), len(profiles.load(arm.profile).config(arm.experiment).seeds)


def _is_complete(arm: Arm, data_dir: str) -> bool:
    done, total = arm_status(arm, data_dir)
    return done == total


def per_seed(arm: Arm, data_dir: str, seeds: Optional[Sequence[int]] = None) -> pd.DataFrame:
    """One row per seed of a complete arm (or per seed of ``seeds``, each done): the deployed policy's final
    numbers and the costs while learning."""
    ev = analysis.final_evals(analysis.load_eval(arm.profile, [arm.experiment], data_dir, seeds))
    tr = analysis.load_train(arm.profile, [arm.experiment], data_dir, seeds)
    rows = []
    for seed, g in tr.groupby("seed"):
        d = ev[(ev.seed == seed) & (ev.policy == arm.policy)].iloc[0]
        b = ev[(ev.seed == seed) & (ev.policy == "baseline")].iloc[0]
        rows.append(
            {
                "seed": int(seed),
                "goal_rate": d.goal_rate,
                "return": d.return_mean,
                "collision_rate": d.collision_rate,
                "baseline_goal_rate": b.goal_rate,
                "deployed_agent_share": d.agent_share,
                "cumulative_regret": float(g.sort_values("episode").cumulative_regret.iloc[-1]),
                "worse_than_baseline": float(worse_than_baseline(g.regret, g.baseline_return).mean()),
                "training_collisions": int(g.collisions.sum()),
                "training_agent_share": float(g.agent_steps.sum() / max(1, g.length.sum())),
            }
        )
    return pd.DataFrame(rows)


CURRICULUM = "jsrl_curriculum"
"""The ``peer`` value of the jump-start arms whose guide horizon follows the curriculum."""


HORIZON_COLUMNS = ("arm", "setting", "seed", "timesteps", "h", "next_h", "total_steps")


def _is_curriculum(arm: Arm) -> bool:
    return profiles.load(arm.profile).config(arm.experiment).peer_kind == CURRICULUM


def curriculum_horizons(data_dir: str, arms: Optional[list[Arm]] = None) -> pd.DataFrame:
    """The guide horizon over training of every complete curriculum arm, from each run's ``jsrl.csv``:
    :data:`HORIZON_COLUMNS`, with h the horizon evaluated and next_h the one used from then on."""
    frames = [_arm_horizons(arm, data_dir) for arm in arms or ARMS if _is_curriculum(arm) and _is_complete(arm, data_dir)]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(HORIZON_COLUMNS))


def _arm_horizons(arm: Arm, data_dir: str, seeds: Optional[Sequence[int]] = None) -> pd.DataFrame:
    """The ``jsrl.csv`` rows of every seed (or of ``seeds``) of a curriculum arm; the caller has checked they are done."""
    from shadowrl.experiments.runfiles import JSRL_CSV

    prof = profiles.load(arm.profile)
    config = prof.config(arm.experiment)
    return pd.concat(
        [
            pd.read_csv(os.path.join(cache.run_dir(data_dir, RunKey(prof.name, arm.experiment, seed)), JSRL_CSV))[
                ["timesteps", "h", "next_h"]
            ].assign(arm=arm.label, setting=arm.setting, seed=seed, total_steps=config.total_steps)
            for seed in (config.seeds if seeds is None else seeds)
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


def _join_notes(*notes: str) -> str:
    return "; ".join(n for n in notes if n)


def table(data_dir: str = "data", horizons: Optional[pd.DataFrame] = None) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """The peers table (one row per arm and setting; numbers, as the CSV keeps them: :func:`render_table`) and the
    per-seed frames of the complete arms.

    ``horizons``: :func:`curriculum_horizons` of ``data_dir``, when the caller has read it already."""
    horizons = curriculum_horizons(data_dir) if horizons is None else horizons
    rows, seeds = [], {}
    for arm in ARMS:
        done, total = arm_status(arm, data_dir)
        base = {"setting": arm.setting, "arm": arm.label, "deploys": arm.deploys, "seeds": done, "seeds planned": total}
        if done < total:
            rows.append({**base, "note": sweep_command(arm.profile, [arm.experiment])})
            continue
        s = per_seed(arm, data_dir)
        seeds[f"{arm.setting}|{arm.label}"] = s
        # complete, so a curriculum arm's schedule is in horizons
        note = curriculum_note(horizons[(horizons.arm == arm.label) & (horizons.setting == arm.setting)]) if _is_curriculum(arm) else ""
        cells = {name: analysis.spread_cells(name, s[column]) for name, (column, _) in SPREADS.items()}
        rows.append(
            {
                **base,
                **cells["goal rate"],
                **analysis.count_cells("seeds above π^b", *_seeds_above(s)),
                **{k: v for name in list(SPREADS)[1:] for k, v in cells[name].items()},
                "note": _join_notes(arm.detail, note),
            }
        )
    return pd.DataFrame(rows), seeds


SPREADS = {
    "goal rate": ("goal_rate", 2),
    "return": ("return", 1),
    "collision rate": ("collision_rate", 2),
    "cumulative regret": ("cumulative_regret", 0),
    "training episodes worse than π^b": ("worse_than_baseline", 2),
    "training collision steps (moves blocked by the obstacle)": ("training_collisions", 0),
    "agent share, training": ("training_agent_share", 2),
    "agent share, deployed": ("deployed_agent_share", 2),
}
"""The peers table's "mean ± std" columns: the per-seed column each summarises, and its digits."""


def render_table(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`table` as read: a complete arm's seed count alone, an incomplete one's "k of n done" with its metric
    cells empty; seeds above π^b as "k of n", spreads as "mean ± std"."""
    complete = (numbers.seeds == numbers["seeds planned"]).to_numpy()
    if not complete.any():  # no arm has its metrics yet
        return numbers.assign(seeds=[f"{k} of {n} done" for k, n in zip(numbers.seeds, numbers["seeds planned"])]).drop(columns="seeds planned")
    shown = analysis.render_numbers(numbers, {n: d for n, (_, d) in SPREADS.items()}, ("seeds above π^b",))
    shown.loc[~complete, [*SPREADS, "seeds above π^b"]] = float("nan")
    shown["seeds"] = [str(k) if c else f"{k} of {n} done" for k, n, c in zip(numbers.seeds, numbers["seeds planned"], complete)]
    return shown.drop(columns="seeds planned")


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


def _leaders(here: dict[str, pd.DataFrame], seed_counts: bool) -> str:
    """'; '-joined clauses, one per :data:`LEADER_METRICS` entry: the arm(s) with the best mean over seeds.

    Means are rounded as printed before they are compared, so arms that print the same value are all named
    (joined by "and": arm labels hold commas). ``seed_counts``: add in how many seeds each goal-rate leader
    beat π^b (k of n, :func:`_above_baseline`)."""
    clauses = []
    for column, what, lowest, digits in LEADER_METRICS:
        means = {k: round(float(v[column].mean()), digits) for k, v in here.items()}
        lead = _best(means, lowest)
        value = f"{means[lead[0]]:,.{digits}f}"
        if column == "goal_rate" and seed_counts:
            value += ", " + _above_baseline([here[k] for k in lead])
        clauses.append(f"{what}: {' and '.join(lead)} ({value})")
    return "; ".join(clauses)


def winners(seeds: dict[str, pd.DataFrame]) -> str:
    """Generated sentences: per setting, which complete arm wins on each of :data:`LEADER_METRICS`."""
    out = []
    for setting in dict.fromkeys(a.setting for a in ARMS):
        here = {k.split("|", 1)[1]: v for k, v in seeds.items() if k.startswith(setting + "|")}
        missing = [a.label for a in ARMS if a.setting == setting and a.label not in here]
        if not here:
            out.append(f"- {setting}: no arm is complete yet.")
            continue
        # while arms are missing, the leaders are only among the complete ones, and the sentence says so
        scope = f", among the {len(here)} of {len(here) + len(missing)} arms complete so far" if missing else ""
        # arm labels hold commas, so the lists are split by semicolons
        out.append(
            f"- {setting}{scope}: {_leaders(here, seed_counts=True)}"
            + (f"; not complete yet ({len(missing)} arm{'s' if len(missing) != 1 else ''}): {'; '.join(missing)}." if missing else ".")
        )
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


def _metric_cells(s: pd.DataFrame, fmt: Callable[[pd.Series, int], str], baseline: bool = False) -> dict[str, str]:
    """The metric columns of a peers table from :func:`per_seed` rows, each written by ``fmt(values, digits)``
    (mean ± std in the complete-arms table, one value per seed in the interim one)."""
    above, n = _seeds_above(s)
    cells = {"goal rate": fmt(s.goal_rate, 2), "seeds above π^b": f"{above} of {n}"}
    if baseline:
        cells["π^b goal rate"] = fmt(s.baseline_goal_rate, 2)
    return {
        **cells,
        "return": fmt(s["return"], 1),
        "collision rate": fmt(s.collision_rate, 2),
        "cumulative regret": fmt(s.cumulative_regret, 0),
        "training episodes worse than π^b": fmt(s.worse_than_baseline, 2),
        "training collision steps (moves blocked by the obstacle)": fmt(s.training_collisions, 0),
        "agent share, training": fmt(s.training_agent_share, 2),
        "agent share, deployed": fmt(s.deployed_agent_share, 2),
    }


def _settings() -> list[str]:
    return list(dict.fromkeys(a.setting for a in ARMS))


def _per_seed_values(v: pd.Series, digits: int = 2) -> str:
    return ", ".join(f"{x:,.{digits}f}" for x in v)


def interim_table(data_dir: str = "data") -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """While a setting's arms are not all complete: every arm of it on the seeds that *all* of them have done.

    A resumable sweep runs the peers seed by seed, so at any stop every arm can be compared on the same
    seeds. The complete-arms table would compare 5 seeds of one arm with none of another; this one
    holds the seed set fixed and shows each seed's value, not a mean over one or two seeds. Returns the
    table and the per-seed frames (keyed ``"setting|arm"``, as :func:`table`).
    """
    rows, frames = [], {}
    for setting in _settings():
        arms = [a for a in ARMS if a.setting == setting]
        done = {a.label: done_seeds(a, data_dir) for a in arms}
        total = {a.label: len(profiles.load(a.profile).config(a.experiment).seeds) for a in arms}
        if all(len(done[label]) == total[label] for label in done):
            continue  # the complete-arms table covers it
        common = sorted(set.intersection(*(set(d) for d in done.values())))
        if not common:
            continue
        for arm in arms:
            s = frames[f"{setting}|{arm.label}"] = per_seed(arm, data_dir, common)
            note = curriculum_note(_arm_horizons(arm, data_dir, common)) if _is_curriculum(arm) else ""
            rows.append(
                {
                    "setting": setting,
                    "arm": arm.label,
                    "deploys": arm.deploys,
                    "seeds": ", ".join(map(str, common)),
                    "arm's runs done": f"{len(done[arm.label])} of {total[arm.label]}",
                    **_metric_cells(s, _per_seed_values, baseline=True),
                    "note": _join_notes(arm.detail, note),
                }
            )
    return pd.DataFrame(rows), frames


def interim_winners(frames: dict[str, pd.DataFrame]) -> str:
    """Generated sentences for the interim table: per setting, on its common seeds only, and said to be interim."""
    out = []
    for setting, common in common_seeds(frames).items():
        here = {k.split("|", 1)[1]: v for k, v in frames.items() if k.startswith(setting + "|")}
        out.append(
            f"- {setting}, interim on seed{'s' if len(common) > 1 else ''} {', '.join(map(str, common))} only (the seeds every "
            f"arm has done; table `peers_interim`): {_leaders(here, seed_counts=len(common) > 1)}."
        )
    return "\n".join(out)


def training_regret(data_dir: str, arms: Optional[list[Arm]] = None, seeds: Optional[dict[str, Sequence[int]]] = None) -> pd.DataFrame:
    """Cumulative regret over training steps for every complete arm: columns arm, setting, seed, timesteps, cumulative_regret.

    ``seeds``: per ``"setting|arm"`` key, the seeds to read instead (each done), as for the interim table;
    an arm with a key is read on those seeds whether or not it is complete."""
    frames = []
    for arm in ARMS if arms is None else arms:
        only = (seeds or {}).get(f"{arm.setting}|{arm.label}")
        if only is None and not _is_complete(arm, data_dir):
            continue
        tr = analysis.load_train(arm.profile, [arm.experiment], data_dir, only)
        frames.append(tr[["seed", "timesteps", "cumulative_regret"]].assign(arm=arm.label, setting=arm.setting))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["arm", "setting", "seed", "timesteps", "cumulative_regret"])


def common_seeds(interim: dict[str, pd.DataFrame]) -> dict[str, list[int]]:
    """Per setting of the interim frames, the seeds its arms are read on (the same for every arm)."""
    return {key.split("|", 1)[0]: sorted(int(x) for x in frame.seed) for key, frame in interim.items()}


def figure_frames(complete: dict[str, pd.DataFrame], interim: dict[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """The per-seed frames the figures draw: a setting with an interim table is drawn from it alone (every
    arm on the same seeds), the other settings from their complete arms."""
    interim_settings = {k.split("|", 1)[0] for k in interim}
    return {**{k: v for k, v in complete.items() if k.split("|", 1)[0] not in interim_settings}, **interim}


HORIZON_FOLLOWUP_PROFILE = "peers_jsrl_h10"
"""The jump-start curriculum at H = 10 against the peers' H = 50 (docs/decisions.md, "What H = 50 means on this task")."""

FOLLOWUP_MAJORITY = 4
"""The follow-up's rule, written before its runs: H = 10 is called better in a setting where its deployed goal rate
is higher in at least this many of the 5 seeds, worse where it is lower in as many; otherwise neither is shown."""


def horizon_followup(data_dir: str = "data") -> tuple[pd.DataFrame, str]:
    """The curriculum at H = 10 against the shipped H = 50 arm, seed by seed, on the seeds both have done.

    Returns one row per setting and seed (goal rate, cumulative regret and the final guide horizon of each)
    and generated sentences: k of n seeds per metric and the verdict of :data:`FOLLOWUP_MAJORITY`, or, for a
    setting with no common seed, how many runs exist and the command that makes them."""
    import dataclasses

    prof = profiles.load(HORIZON_FOLLOWUP_PROFILE)
    rows, lines = [], []
    for name in prof.names():
        base = next(a for a in ARMS if a.experiment == prof.split(name)[0])
        horizon = prof.config(name).peer.jsrl_max_horizon  # type: ignore[union-attr]
        follow = dataclasses.replace(base, label=f"{base.label}, H = {horizon}", profile=prof.name, experiment=name)
        done, total = done_seeds(follow, data_dir), len(prof.config(name).seeds)
        common = sorted(set(done) & set(done_seeds(base, data_dir)))
        if not common:
            lines.append(f"- {base.setting}: not run yet ({len(done)} of {total} runs): `{sweep_command(prof.name, [name])}`.")
            continue
        old, new = per_seed(base, data_dir, common), per_seed(follow, data_dir, common)
        final_h = {label: _arm_horizons(arm, data_dir, common).groupby("seed").next_h.last() for label, arm in (("old", base), ("new", follow))}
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
        if n < total:
            verdict = f"interim ({n} of {total} seeds; judged at {total})"
        else:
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

    table: pd.DataFrame  #: every arm, numbers (:func:`render_table` shows them)
    interim: pd.DataFrame  #: every arm of an unfinished setting on its common seeds (empty once all are complete)
    summary: str  #: the generated sentences (``peers_summary.md``)
    followup: pd.DataFrame  #: :func:`horizon_followup`, per setting and seed (empty before its runs)
    followup_summary: str  #: its sentences (``peers_jsrl_h10_summary.md``): k of n seeds and the verdict, or the command that makes the runs


def report(data_dir: str, figures_dir: str) -> PeerReport:
    """Write the peers tables and figures (regret over training; final goal rate against regret; the JSRL horizon)."""
    from shadowrl.report import plots

    horizons = curriculum_horizons(data_dir)
    tab, seeds = table(data_dir, horizons)
    analysis.write_table(
        tab,
        "peers",
        os.path.join(figures_dir, "tables"),
        caption="Shadow mode and its peers: deployed policy and the cost while learning, mean ± std over seeds.",
        render=render_table,
    )
    text = winners(seeds)
    interim, interim_seeds = interim_table(data_dir)
    _write_or_remove(
        interim,
        "peers_interim",
        figures_dir,
        "Interim, while the peers' runs land: every arm of a setting on the seeds all of its arms have done; one value per seed.",
    )
    if len(interim):
        text += "\n" + interim_winners(interim_seeds)
    followup, followup_text = horizon_followup(data_dir)
    _write_or_remove(
        followup,
        HORIZON_FOLLOWUP_PROFILE,
        figures_dir,
        "Follow-up: the jump-start curriculum at H = 10 against H = 50, seed by seed (docs/decisions.md).",
    )
    with open(os.path.join(figures_dir, "tables", "peers_summary.md"), "w") as f:
        f.write(text + "\n")
    with open(os.path.join(figures_dir, "tables", f"{HORIZON_FOLLOWUP_PROFILE}_summary.md"), "w") as f:
        f.write(followup_text + "\n")
    shown = figure_frames(seeds, interim_seeds)
    regret = training_regret(
        data_dir, [a for a in ARMS if f"{a.setting}|{a.label}" in shown], seeds={k: sorted(v.seed) for k, v in interim_seeds.items()}
    )
    common = common_seeds(interim_seeds)
    interim_note = ("; interim: " + ", ".join(f"{st} on seed {', '.join(map(str, v))}" for st, v in common.items())) if common else ""
    if len(regret):
        shadow = {a.label for a in ARMS if a.method == "shadow mode"}
        plots.save_figure(
            plots.peer_regret(regret, f"Cumulative regret against the baseline while learning (thin: seeds; dashed: peers){interim_note}", shadow),
            "peers_regret",
            figures_dir,
        )
        plots.save_figure(
            plots.peer_tradeoff(
                shown, f"Deployed goal rate against the regret while learning (one point per seed; squares: peers){interim_note}", shadow
            ),
            "peers_tradeoff",
            figures_dir,
        )
    interim_horizons = [
        _arm_horizons(a, data_dir, sorted(interim_seeds[f"{a.setting}|{a.label}"].seed))
        for a in ARMS
        if _is_curriculum(a) and f"{a.setting}|{a.label}" in interim_seeds
    ]
    horizons = pd.concat([horizons[~horizons.setting.isin(common)], *interim_horizons], ignore_index=True)
    if len(horizons):
        plots.save_figure(
            plots.jsrl_horizons(horizons, f"Jump-start RL curriculum: the guide horizon over training, per seed{interim_note}"),
            "peers_jsrl_horizon",
            figures_dir,
        )
    return PeerReport(tab, interim, text, followup, followup_text)


def _write_or_remove(table: pd.DataFrame, name: str, figures_dir: str, caption: str) -> None:
    """Write a table that has rows; remove one that has none now, so no file is left over from an earlier state."""
    tables = os.path.join(figures_dir, "tables")
    if len(table):
        analysis.write_table(table, name, tables, caption=caption)
        return
    for ext in (".csv", ".md", ".tex"):
        if os.path.exists(os.path.join(tables, name + ext)):
            os.remove(os.path.join(tables, name + ext))


__all__ = [
    "ARMS",
    "Arm",
    "FOLLOWUP_MAJORITY",
    "HORIZON_FOLLOWUP_PROFILE",
    "PeerReport",
    "horizon_followup",
    "arm_status",
    "curriculum_horizons",
    "curriculum_note",
    "common_seeds",
    "done_seeds",
    "figure_frames",
    "interim_table",
    "interim_winners",
    "per_seed",
    "render_table",
    "report",
    "table",
    "training_regret",
    "winners",
]
