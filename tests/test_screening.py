"""The agent-decision screening's criterion (docs/decisions.md), on synthetic eval rows."""

from __future__ import annotations

import pandas as pd
import pytest

from shadowrl.report import analysis, screening, variant_confirmation
from shadowrl.report.screening import CONTROL

DENSE, SPARSE, LAM2 = "agent_decision_dense_eps02", "agent_decision_sparse_eps002", "agent_decision_sparse_eps002_lam2"
STEPS = (40_000, 45_000, 50_000)


def _rows(variant: str, exp: str, seed: int, goal: float, shares: tuple[float, float, float], base: float = 0.5) -> list[dict]:
    rows = []
    for t, share in zip(STEPS, shares):
        rows.append(dict(variant=variant, experiment=exp, seed=seed, timesteps=t, policy="combined", goal_rate=goal, agent_share=share))
        rows.append(dict(variant=variant, experiment=exp, seed=seed, timesteps=t, policy="baseline", goal_rate=base, agent_share=0.0))
    return rows


def _variant(name: str, goals: dict[tuple[str, int], float], shares=(0.3, 0.2, 0.1)) -> list[dict]:
    return [r for (exp, seed), g in goals.items() for r in _rows(name, exp, seed, g, shares)]


def _full(name: str, good: set[tuple[str, int]], shares=(0.3, 0.2, 0.1)) -> list[dict]:
    return _variant(name, {(e, s): 0.9 if (e, s) in good else 0.5 for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}, shares)


def test_per_run_delta_and_frozen():
    df = pd.DataFrame(
        _rows("v", DENSE, 0, 0.8, (0.2, 0.1, 0.0))
        + _rows("v", DENSE, 1, 0.5, (0.0, 0.0, 0.0))
        + _rows("v", DENSE, 2, 0.0, (1.0, 1.0, 1.0))
        + _rows("v", LAM2, 0, 0.5, (1.0, 0.0, 0.0))
    )
    runs = screening.per_run(df).set_index(["experiment", "seed"])
    assert runs.loc[(DENSE, 0), "delta"] == 0.8 - 0.5
    assert list(runs.frozen) == [False, True, True, False]  # frozen only when all of the last three are 0, or all 1
    assert list(runs.frozen_at) == ["", "π^b", "agent", ""]
    assert runs.frozen_since.tolist()[1:3] == [40_000, 40_000] and pd.isna(runs.frozen_since.iloc[0])


def test_summary_qualification_needs_complete_k3_and_beating_the_control():
    good3 = {(DENSE, 0), (DENSE, 2), (LAM2, 1)}
    rows = (
        _full(CONTROL, set(), shares=(0.0, 0.0, 0.0))
        + _full("winner", good3)
        + _full("two", {(DENSE, 0), (LAM2, 0)})
        + _variant("partial", {(DENSE, 0): 0.9, (DENSE, 1): 0.9, (DENSE, 2): 0.9})
    )
    numbers = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["winner", "two", "partial", "unstarted"])
    assert (numbers.set_index("variant").loc["winner", ["k (ranked runs above π^b)", "k (ranked runs above π^b) of"]] == [3, 6]).all()
    table = screening.render_summary(numbers).set_index("variant")  # the table as read: counts "k of n", "–" where not started
    assert bool(table.loc["winner", "qualifies"]) and table.loc["winner", "k (ranked runs above π^b)"] == "3 of 6"
    assert table.loc["unstarted", ["k (ranked runs above π^b)", "frozen runs", "agent share (all runs)"]].tolist() == ["–"] * 3
    assert not table.loc["two", "qualifies"]  # k = 2 < 3
    assert not table.loc["partial", "qualifies"]  # 3 of 3 ranked runs above, but not complete
    assert not table.loc[CONTROL, "qualifies"]
    assert table.loc[CONTROL, "frozen runs"] == "9 of 9" and table.loc[CONTROL, "frozen at π^b / agent"] == "9 / 0"
    assert table.loc["unstarted", "stage"] == "not started" and table.loc["unstarted", "runs"] == 0
    assert list(table.index[:2]) == ["winner", "two"]  # complete variants first, by k


def test_stage_of_the_staged_screen():
    def stage(goals):
        return screening.stage(screening.per_run(pd.DataFrame(_variant("v", goals))), expected_runs=9)

    assert stage({(DENSE, 0): 0.9}) == "probe running (1 of 2)"
    assert stage({(DENSE, 0): 0.5, (LAM2, 0): 0.2}).startswith("dropped at the probe (0 of 2")
    assert stage({(DENSE, 0): 0.5, (LAM2, 0): 0.7}).startswith("passed the probe (1 of 2); stage 2: 2 of 9")
    assert stage({(DENSE, 1): 0.9, (LAM2, 1): 0.9}) == "probe running (0 of 2)"  # the probe is seed 0's runs
    assert stage({(e, s): 0.5 for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}) == "complete"


def test_confirmation_end_to_end_at_a_tiny_budget(tmp_path, monkeypatch):
    """A tiny ad_confirm profile (in a temporary profile folder): status, the verdict, tables, and the
    confirmed variant's Fig. 3 and lambda sweep drawn by the paper-set figure code."""
    import shutil

    import yaml

    from shadowrl.experiments import profiles
    from shadowrl.experiments.sweep import sweep
    from shadowrl.report import curves

    profile_dir = tmp_path / "profiles"
    shutil.copytree(profiles.PROFILE_DIR, profile_dir)
    (profile_dir / "ad_confirm.yaml").write_text(
        yaml.safe_dump(
            {
                "name": "ad_confirm",
                "experiments": [DENSE, LAM2],
                "variants": {"twin_min": {"n_critics": 2}},
                "defaults": {
                    "total_steps": 200,
                    "eval_every": 100,
                    "test_episodes": 2,
                    "seeds": [5],
                    "learning_starts": 50,
                    "batch_size": 16,
                    "net_arch": [16, 16],
                    "test_seed_offset": 2_000_000,
                },
            }
        )
    )
    monkeypatch.setattr(profiles, "PROFILE_DIR", str(profile_dir))
    data, figures_dir = str(tmp_path / "data"), str(tmp_path / "figures")
    table, verdicts, note = variant_confirmation.confirmation_report(data, figures_dir)
    assert table.empty and note.startswith("0 of 2 runs of `ad_confirm` are done; make the rest with")
    assert variant_confirmation.confirmed_variants(data) == []

    assert sweep("ad_confirm", [f"{DENSE}-twin_min"], workers=1, data_dir=data).ok
    table, verdicts, note = variant_confirmation.confirmation_report(data, figures_dir)
    assert list(table.experiment) == [DENSE] and table.seeds.iloc[0] == 1
    assert "`twin_min`: not judged yet (1 of 2 runs" in note  # one ranked experiment is missing
    assert screening.NOT_IN_SCOPE not in set(verdicts.iloc[0].values)  # its λ=2 run is still to come
    assert variant_confirmation.confirmed_variants(data) == []

    assert sweep("ad_confirm", None, workers=1, data_dir=data).ok
    table, verdicts, note = variant_confirmation.confirmation_report(data, figures_dir)
    assert set(table.experiment) == {DENSE, LAM2} and "twin_min" in set(verdicts.variant)
    runs = screening.per_run(screening.load_variants(profiles.load("ad_confirm"), data))
    k = {e: int((runs[runs.experiment == e].delta > 0).sum()) for e in (DENSE, LAM2)}
    # 1 seed can never reach the 4-of-5 quorum, so the verdict must say "not confirmed" with the counts
    assert f"**not confirmed**: π^c above π^b in {k[DENSE]} of 1 seeds ({DENSE}) and {k[LAM2]} of 1 seeds ({LAM2})" in note
    assert (tmp_path / "figures" / "confirmation_ad_confirm.png").exists()
    assert (tmp_path / "figures" / "tables" / "confirmation_ad_confirm.md").exists()

    # a caller that holds the screen's summary passes it, and the note names the variant's role from it
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    held = screening.summary(pd.DataFrame(_full("twin_min", ranked) + _full(CONTROL, set())), expected_runs=9)
    assert "`twin_min` (the screen's choice): **not confirmed**" in variant_confirmation.confirmation(data, screen=held)[3]
    assert "`twin_min` (the screen's choice)" not in note  # without it, the (absent) ad_screen runs are read

    assert variant_confirmation.confirmed_variants(data) == ["twin_min"]
    df, facts = variant_confirmation.variant_eval(data, "twin_min")
    assert set(df.experiment) == {DENSE, LAM2} and "variant twin_min: seeds 5-5, held-out test set, 200 steps" in facts
    curves.fig3_agent_decision("reduced", data, figures_dir, variant="twin_min")
    _, sweep_table = curves.lambda_sweep("reduced", data, figures_dir, variant="twin_min")
    assert (tmp_path / "figures" / "fig3_agent_decision_twin_min.png").exists()
    assert list(sweep_table["lambda"]) == [2.0]


def test_a_claim_outside_a_complete_variants_runs_reads_as_scope_not_as_waiting():
    """A variant confirmed on two experiments only (the DDPG form in ``ad_confirm``) has no sparse λ=0 run, ever."""
    everywhere = {(e, s) for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}
    two = _variant("two", {(e, s): 0.9 for e in (DENSE, LAM2) for s in (0, 1, 2)})
    df = pd.DataFrame(_full("all", everywhere) + two).assign(return_mean=lambda d: 100 * d.goal_rate, final_distance=1.0, collision_rate=0.0)
    lam0 = next(c for c in screening.claim_verdicts(df).columns if "(λ=0)" in c)
    waiting = screening.claim_verdicts(df).set_index("variant")
    assert waiting.loc["two", lam0] == screening.NO_RUNS_YET and waiting.loc["all", lam0] not in (screening.NO_RUNS_YET, screening.NOT_IN_SCOPE)
    done = screening.claim_verdicts(df, complete=frozenset({"all", "two"})).set_index("variant")
    assert done.loc["two", lam0] == screening.NOT_IN_SCOPE and done.loc["all", lam0] == waiting.loc["all", lam0]


def test_confirmation_says_when_no_variant_is_chosen(tmp_path):
    table, verdicts, df, note = variant_confirmation.confirmation(str(tmp_path), profile="no_such_confirm_profile")
    assert table.empty and "has not finished choosing" in note


def _table(stages_k_q: list[tuple[str, str, int, bool]]) -> pd.DataFrame:
    return pd.DataFrame([{"variant": v, "stage": st, "k (ranked runs above π^b)": k, "qualifies": q} for v, st, k, q in stages_k_q])


def test_choose_applies_the_declared_rule():
    ctrl = (CONTROL, "control", 0, False)
    with pytest.raises(ValueError, match="not finished.*still open: b"):
        screening.choose(_table([("a", "complete", 3, True), ctrl, ("b", "passed the probe (1 of 2); stage 2: 2 of 9 runs", 1, False)]))
    finished = [
        ("a", "complete", 4, True),
        ("b", "complete", 3, True),
        ctrl,
        ("c", "dropped at the probe (0 of 2 above π^b)", 0, False),
    ]
    assert screening.choose(_table(finished)) == ["a"]  # the second has a lower k
    tie = [("a", "complete", 4, True), ("b", "complete", 4, True), ctrl]
    assert screening.choose(_table(tie)) == ["a", "b"]
    assert screening.choose(_table([("a", "complete", 2, False), ctrl])) == []


def test_confirm_profile_is_a_valid_profile_over_every_agent_decision_experiment(tmp_path):
    import yaml

    from shadowrl.experiments import profiles, registry

    spec = variant_confirmation.confirm_profile("ad_screen", ["twin_min"])
    path = tmp_path / "ad_confirm.yaml"
    path.write_text(yaml.safe_dump(spec))
    prof = profiles.load(str(path))
    agent = [n for n, c in registry.EXPERIMENTS.items() if c.switch == "agent"]
    assert len(agent) == 6 and prof.names() == [f"{e}-twin_min" for e in agent]
    cfg = prof.config(f"{DENSE}-twin_min")
    assert cfg.sb3.n_critics == 2 and list(cfg.seeds) == [5, 6, 7, 8, 9]
    assert cfg.total_steps == 100_000 and cfg.test_seed_offset == 2_000_000
    with pytest.raises(ValueError, match=r"variants: \['nope'\] not in study"):
        variant_confirmation.confirm_profile("ad_screen", ["nope"])


def test_stage2_runs_the_variants_that_passed_the_probe_best_first():
    rows = (
        _variant("weak", {(DENSE, 0): 0.6, (LAM2, 0): 0.5})
        + _variant("strong", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})
        + _variant("dropped", {(DENSE, 0): 0.5, (LAM2, 0): 0.0})
        + _variant("running", {(DENSE, 0): 0.9})
        + _full("complete", {(DENSE, 0)})
        + _full(CONTROL, set())
    )
    assert screening.stage2_order(screening.per_run(pd.DataFrame(rows)), expected_runs=9) == ["strong", "weak"]


def test_next_command_follows_the_declared_order(tmp_path):
    """Stage 2 of the variants that passed both probes, then the open probes, then the rest of stage 2; ranked runs first."""
    import yaml

    from shadowrl.experiments import profiles

    path = tmp_path / "screen.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "screen",
                "experiments": [DENSE, SPARSE, LAM2],
                "defaults": {"seeds": [0, 1, 2]},
                "variants": {"strong": {"n_critics": 2}, "weak": {"algo": "td3"}, "fresh": {"eta": 0.25}},
            }
        )
    )
    prof = profiles.load(str(path))
    stage2 = "python -m shadowrl sweep --profile screen --experiments "
    weak = _variant("weak", {(DENSE, 0): 0.6, (LAM2, 0): 0.5})  # passes one probe of two
    rows = _variant("strong", {(DENSE, 0): 0.9, (LAM2, 0): 0.9}) + weak
    df = pd.DataFrame(rows)
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    # ranked runs first: the unranked (lambda=0 sparse) runs wait until no listed variant misses a ranked run
    ranked_seed = "python -m shadowrl sweep --profile screen --seeds {} --experiments "
    assert screening.next_command(prof, table, df) == ranked_seed.format(1) + f"{DENSE}-strong {LAM2}-strong"
    seed1 = _variant("strong", {(e, s): 0.9 for e in (DENSE, LAM2) for s in (0, 1)}) + weak
    df = pd.DataFrame(seed1)
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    assert screening.next_command(prof, table, df) == ranked_seed.format(2) + f"{DENSE}-strong {LAM2}-strong"
    ranked_done = _variant("strong", {(e, s): 0.9 for e in (DENSE, LAM2) for s in (0, 1, 2)}) + weak
    df = pd.DataFrame(ranked_done)
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    assert screening.next_command(prof, table, df) == stage2 + " ".join(f"{e}-strong" for e in (DENSE, SPARSE, LAM2))
    df = pd.DataFrame(weak + _full("strong", {(DENSE, 0)}))
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    assert screening.next_command(prof, table, df) == f"python -m shadowrl sweep --profile screen --seeds 0 --experiments {DENSE}-fresh"
    df = pd.DataFrame(weak + _full("strong", {(DENSE, 0)}) + _variant("fresh", {(DENSE, 0): 0.9}))  # the probe's second run next
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    assert screening.next_command(prof, table, df) == f"python -m shadowrl sweep --profile screen --seeds 0 --experiments {LAM2}-fresh"
    df = pd.DataFrame(weak + _full("strong", {(DENSE, 0)}) + _variant("fresh", {(DENSE, 0): 0.5, (LAM2, 0): 0.5}))
    table = screening.summary(df, expected_runs=9, variants=list(prof.variants))
    assert screening.next_command(prof, table, df) == ranked_seed.format(1) + f"{DENSE}-weak {LAM2}-weak"


def test_a_variant_that_cannot_reach_the_complete_leaders_k_is_out_of_reach():
    """The exact skip: at most k = 5 of 6 left cannot tie a complete leader at 6, whatever its missing runs show."""
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    one_of_two = _variant("one_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.5})
    two_of_two = _variant("two_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})
    rows = _full("leader", ranked) + one_of_two + two_of_two + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["leader", "one_of_two", "two_of_two", "fresh"]).set_index("variant")
    assert table.loc["one_of_two", "stage"].startswith("out of reach (at most k = 5 of 6, below the complete leader's 6)")
    assert table.loc["two_of_two", "stage"].startswith("passed the probe (2 of 2)")  # can still tie at 6
    assert table.loc["fresh", "stage"] == "not started"
    with pytest.raises(ValueError, match="still open: two_of_two, fresh"):
        screening.choose(table.reset_index())
    # A leader at k = 5 leaves the one-of-two variant in reach (it can tie), and a tie is the second choice.
    weaker = _full("leader", ranked - {(LAM2, 2)}) + one_of_two + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(weaker), expected_runs=9).set_index("variant")
    assert table.loc["one_of_two", "stage"].startswith("passed the probe (1 of 2)")
    # Once every open variant is out of reach, the screen is finished and the leader is chosen.
    finished = _full("leader", ranked) + one_of_two + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(finished), expected_runs=9)
    assert screening.screen_finished(table) and screening.choose(table) == ["leader"]


def test_a_variant_ranked_below_two_complete_ties_is_out_of_reach():
    """With two complete variants at k = 6, a variant whose six ranked runs are done and whose (final) mean delta
    is below the second's cannot enter the choice: its unranked runs are skipped. One above it stays in reach."""
    ranked = [(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)]
    full = lambda name, goal: _variant(name, {**{r: goal for r in ranked}, **{(SPARSE, s): 0.5 for s in (0, 1, 2)}})  # noqa: E731
    rows = (
        full("first", 0.95)
        + full("second", 0.9)
        + _variant("below", {r: 0.85 for r in ranked})
        + _variant("above", {r: 0.92 for r in ranked})
        + _variant("open", {r: 0.99 for r in ranked[:4]})
        + _full(CONTROL, set())
    )
    table = screening.summary(pd.DataFrame(rows), expected_runs=9).set_index("variant")
    assert table.loc["below", "stage"].startswith("out of reach (k = 6 of 6 and a final mean Δ of 0.350, below `second`")
    assert table.loc["above", "stage"].startswith("passed the probe")  # 0.42 > 0.40: it could displace the second
    assert table.loc["open", "stage"].startswith("passed the probe")  # ranked runs missing: its mean delta is not final
    # with only one complete variant at k = 6 there is no second to compare with
    table = screening.summary(
        pd.DataFrame(full("first", 0.95) + _variant("below", {r: 0.85 for r in ranked}) + _full(CONTROL, set())), expected_runs=9
    ).set_index("variant")
    assert table.loc["below", "stage"].startswith("passed the probe")


def test_findings_name_the_stages():
    from shadowrl.report import findings

    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = _full("leader", ranked) + _variant("one_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.5}) + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["leader", "one_of_two", "fresh"])
    text = findings.screening_findings(table, "note").data
    assert "Qualified for confirmation: `leader`." in text
    assert "Out of reach" in text and "`one_of_two`" in text and "Not started: `fresh`." in text
    assert "The screen is finished" not in text  # `fresh` is still open
    finished = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["leader", "one_of_two"])
    assert "The screen is finished; its rule chose `leader` for confirmation" in findings.screening_findings(finished, "note").data


def test_readings_table_names_each_reading_and_whether_it_is_finished(tmp_path):
    import yaml

    path = tmp_path / "screen.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "screen",
                "experiments": [DENSE, SPARSE, LAM2],
                "defaults": {"seeds": [0, 1, 2]},
                "variants": {
                    "leader": {"algo": "td3", "decision_gradient": "inverting_linear"},
                    "bern": {"decision_rule": "bernoulli"},
                    "eta": {"eta": 0.25},
                },
            }
        )
    )
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = _full("leader", ranked) + _variant("bern", {(DENSE, 0): 0.5, (LAM2, 0): 0.5}) + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["leader", "bern", "eta"])
    readings = screening.readings_table(str(path), table).set_index("reading")
    assert len(readings) == 8
    done = "finished (measured, or excluded with its reason)"
    row = lambda n: readings.loc[next(r for r in readings.index if r.startswith(f"{n} "))]  # noqa: E731
    assert row(1)["variants (stage)"] == "bern (dropped at the probe)" and row(1)[done] == "yes: 1 of 1 variants"
    assert row(4)["variants (stage)"] == "eta (not started)" and row(4)[done] == "not yet: 0 of 1 variants"
    assert row(6)["variants (stage)"] == row(7)["variants (stage)"] == "leader (complete, k = 6 of 6)"
    assert row(5)["variants (stage)"] == "" and row(5)[done] == "not yet: 0 of 0 variants"


def test_short_stage_words_for_the_figure():
    assert screening.short_stage("complete", "6 of 6") == "complete, k = 6 of 6"
    assert screening.short_stage("dropped at the probe (0 of 2 above π^b)", "0 of 2") == "dropped at the probe"
    assert screening.short_stage("passed the probe (2 of 2); stage 2: 4 of 9 runs", "4 of 4") == "stage 2, k = 4 of 4 so far"
    assert screening.short_stage("out of reach (at most k = 5 of 6, below the complete leader's 6); not run further", "1 of 2") == "out of reach"


def test_remaining_runs_bounds_what_the_screen_still_needs():
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = (
        _full("leader", ranked)
        + _variant("stage2", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})
        + _variant("half_probe", {(DENSE, 0): 0.9})
        + _variant("reach", {(DENSE, 0): 0.9, (LAM2, 0): 0.5})
        + _full(CONTROL, set())
    )
    table = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["leader", "stage2", "half_probe", "reach", "fresh"])
    # at most: stage2 7 runs; half_probe its other 8; reach: out of reach, none; fresh: 9.
    # At least: against the leader's k = 6, one ranked run at or below pi^b puts stage2, half_probe or fresh out of reach.
    assert screening.remaining_runs(table, screening.per_run(pd.DataFrame(rows)), 9, 6) == (1 + 1 + 1, 7 + 8 + 9)
    # without a qualifying complete leader: stage2 needs all 7, an open probe its probe runs (half_probe 1, fresh 2)
    table = table[table.variant != "leader"].assign(stage=lambda t: t.stage.str.replace(r"^out of reach.*", "passed the probe (1 of 2)", regex=True))
    assert screening.remaining_runs(table, screening.per_run(pd.DataFrame(rows)), 9, 6) == (7 + 1 + 7 + 2, 7 + 8 + 7 + 9)


def test_core_hours_note_counts_the_runs_left_from_the_study_rows(tmp_path):
    from shadowrl.experiments import profiles

    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = pd.DataFrame(_full("leader", ranked) + _variant("stage2", {(DENSE, 0): 0.9, (LAM2, 0): 0.9}) + _full(CONTROL, set()))
    table = screening.summary(rows, expected_runs=9, variants=["leader", "stage2"])
    prof = profiles.load("ad_screen")
    # no finished run under tmp_path, so no wall times: the note gives the run bounds alone (stage2: 1 at least, 7 at most)
    assert screening.core_hours_note(prof, str(tmp_path), table, rows) == "the screen needs 1-7 more runs"


def _screen(finished: bool) -> pd.DataFrame:
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = _full("leader", ranked) + _full("runner_up", ranked - {(LAM2, 2)}) + _full(CONTROL, set())
    if not finished:
        rows += _variant("open", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})
    return screening.summary(pd.DataFrame(rows), expected_runs=9)


def test_leader_role_and_the_variants_the_confirmation_holds():
    open_screen, finished = _screen(False), _screen(True)
    assert screening.leader(open_screen) == "leader" and screening.leader(pd.DataFrame()) is None
    assert variant_confirmation.confirmation_role("leader", pd.DataFrame()) == ""  # no screen runs: nothing to say
    assert variant_confirmation.confirmation_role("leader", open_screen).startswith("the screen's leader so far, confirmed early")
    assert variant_confirmation.confirmation_role("leader", finished) == "the screen's choice"
    assert variant_confirmation.confirm_variants(finished, []) == ["leader"]  # the runner-up's k (5) is below the leader's (6)
    assert variant_confirmation.confirm_variants(finished, ["leader"]) == ["leader"]
    assert variant_confirmation.confirm_variants(finished, ["early"]) == ["leader", "early"]  # a leader confirmed early stays listed
    assert variant_confirmation.confirmation_role("early", finished).startswith("confirmed early as the leader; not the screen's final choice")


def test_chooser_writes_the_leader_early_and_then_the_choice(tmp_path, monkeypatch, capsys):
    import importlib.util
    import os

    import yaml

    from shadowrl.experiments import profiles

    spec = importlib.util.spec_from_file_location("choose", os.path.join(os.path.dirname(__file__), "..", "scripts", "choose_ad_variants.py"))
    choose = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(choose)
    screen_path = os.path.join(profiles.PROFILE_DIR, "ad_screen.yaml")
    tables = iter([_screen(False), _screen(False), _screen(True)])
    monkeypatch.setattr(screening, "study_summary", lambda prof, data_dir: (next(tables), "note", pd.DataFrame()))
    monkeypatch.setattr(screening, "next_command", lambda *a: None)
    monkeypatch.setattr(screening, "core_hours_note", lambda *a: "")
    monkeypatch.setattr(
        screening,
        "choose",
        lambda table: ["td3_invert_linear"] if screening.screen_finished(table) else (_ for _ in ()).throw(ValueError("the screen is not finished")),
    )
    monkeypatch.setattr(screening, "leader", lambda table: "td3_invert_linear")
    monkeypatch.setattr(profiles, "PROFILE_DIR", str(tmp_path))
    assert choose.main(["--study", screen_path, "--write"]) == 1  # nothing is chosen while the screen is open
    assert not (tmp_path / "ad_confirm.yaml").exists()
    assert choose.main(["--study", screen_path, "--write-leader"]) == 0
    written = yaml.safe_load((tmp_path / "ad_confirm.yaml").read_text())
    assert list(written["variants"]) == ["td3_invert_linear"] and written["defaults"]["seeds"] == [5, 6, 7, 8, 9]
    assert choose.main(["--study", screen_path, "--write"]) == 0
    assert "already holds td3_invert_linear; nothing to write" in capsys.readouterr().out
    # --next prints the next command alone (what scripts/run_staged_screen.sh runs), and nothing once finished
    tables = iter([_screen(False), _screen(True)])
    monkeypatch.setattr(screening, "next_command", lambda prof, table, df: None if screening.screen_finished(table) else "python -m shadowrl sweep X")
    assert choose.main(["--study", screen_path, "--next"]) == 0 and capsys.readouterr().out == "python -m shadowrl sweep X\n"
    assert choose.main(["--study", screen_path, "--next"]) == 0 and capsys.readouterr().out == ""


def test_study_summary_note_says_the_shipped_screen_is_finished():
    """The shipped screen: 73 runs done, the rest skipped because they cannot change the choice."""
    import os

    from shadowrl.experiments import profiles

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    prof = profiles.load("ad_screen")
    table, note, _ = screening.study_summary(prof, data)
    done = len(analysis.done_runs(prof, data))
    total = sum(len(prof.config(n).seeds) for n in prof.names())
    assert screening.screen_finished(table) and 0 < done < total
    assert note == f"{done} of {total} runs of study 'ad_screen' are done; the staged screen is finished (the rest are skipped)"


def test_compact_stages_moves_each_reason_below_the_table_once():
    table = pd.DataFrame(
        {
            "variant": ["a", "b", "c", "d"],
            "stage": [
                "complete",
                "out of reach (at most k = 5 of 6, below the complete leader's 6); not run further",
                "out of reach (at most k = 5 of 6, below the complete leader's 6); not run further",
                "dropped at the probe (0 of 2 above π^b)",
            ],
        }
    )
    compact, reasons = screening.compact_stages(table)
    assert list(compact.stage) == ["complete", "out of reach", "out of reach", "dropped at the probe"]
    assert reasons.splitlines() == [
        "- out of reach: at most k = 5 of 6, below the complete leader's 6: `b`, `c`.",
        "- dropped at the probe: 0 of 2 above π^b: `d`.",
    ]
    assert list(table.stage)[1].startswith("out of reach (")  # the summary itself keeps the full text
