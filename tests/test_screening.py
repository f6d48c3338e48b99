"""The agent-decision screening's criterion (docs/decisions.md), on synthetic eval rows."""

from __future__ import annotations

import pandas as pd
import pytest

from shadowrl.report import analysis, screening, study, variant_confirmation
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
    numbers = screening.summary(pd.DataFrame(rows), expected_runs=9)
    assert (numbers.set_index("variant").loc["winner", ["k (ranked runs above π^b)", "k (ranked runs above π^b) of"]] == [3, 6]).all()
    table = screening.render_summary(numbers).set_index("variant")  # the table as read: counts "k of n"
    assert bool(table.loc["winner", "qualifies"]) and table.loc["winner", "k (ranked runs above π^b)"] == "3 of 6"
    assert table.loc["partial", ["k (ranked runs above π^b)", "frozen runs", "agent share (all runs)"]].tolist() == [
        "3 of 3",
        "0 of 3",
        "0.10 ± 0.00",
    ]
    assert not table.loc["two", "qualifies"]  # k = 2 < 3
    assert not table.loc["partial", "qualifies"]  # 3 of 3 ranked runs above, but not complete
    assert not table.loc[CONTROL, "qualifies"]
    assert table.loc[CONTROL, "frozen runs"] == "9 of 9" and table.loc[CONTROL, "frozen at π^b / agent"] == "9 / 0"
    assert set(table.index) == {CONTROL, "winner", "two", "partial"}  # a row per variant with runs: the closed screen has no other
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
    assert table.empty and note == "`ad_confirm`: 0 of 2 runs done; `python -m shadowrl sweep --profile ad_confirm` resumes."
    assert variant_confirmation.confirmed_variants(data) == []

    assert sweep("ad_confirm", [f"{DENSE}-twin_min"], workers=1, data_dir=data).ok
    table, verdicts, note = variant_confirmation.confirmation_report(data, figures_dir)
    assert table.empty and note.startswith("`ad_confirm`: 1 of 2 runs done; ")  # read once its runs are in
    assert variant_confirmation.confirmed_variants(data) == []

    assert sweep("ad_confirm", None, workers=1, data_dir=data).ok
    # a caller that holds the screen's summary passes it, and the note names the variant's role from it
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    held = screening.summary(pd.DataFrame(_full("twin_min", ranked) + _full(CONTROL, set())), expected_runs=9)
    table, verdicts, note = variant_confirmation.confirmation_report(data, figures_dir, screen=held)
    assert set(table.experiment) == {DENSE, LAM2} and "twin_min" in set(verdicts.variant)
    runs = screening.per_run(study.eval_rows(profiles.load("ad_confirm"), data))
    k = {e: int((runs[runs.experiment == e].delta > 0).sum()) for e in (DENSE, LAM2)}
    # 1 seed can never reach the 4-of-5 quorum, so the verdict must say "not confirmed" with the counts
    assert f"**not confirmed**: π^c above π^b in {k[DENSE]} of 1 seeds ({DENSE}) and {k[LAM2]} of 1 seeds ({LAM2})" in note
    assert (tmp_path / "figures" / "confirmation_ad_confirm.png").exists()
    assert (tmp_path / "figures" / "tables" / "confirmation_ad_confirm.md").exists()

    assert "`twin_min` (the screen's choice): **not confirmed**" in note
    with pytest.raises(analysis.MissingResultsError):  # without it, the closed screen's runs are read: absent here, an error
        variant_confirmation.confirmation(data)

    assert variant_confirmation.confirmed_variants(data) == ["twin_min"]
    df, facts = variant_confirmation.variant_eval(data, "twin_min")
    assert set(df.experiment) == {DENSE, LAM2} and "variant twin_min: seeds 5-5, held-out test set, 200 steps" in facts
    curves.fig3_agent_decision("reduced", data, figures_dir, variant="twin_min")
    _, sweep_table = curves.lambda_sweep("reduced", data, figures_dir, variant="twin_min")
    assert (tmp_path / "figures" / "fig3_agent_decision_twin_min.png").exists()
    assert list(sweep_table["lambda"]) == [2.0]


def test_a_claim_outside_a_complete_variants_runs_reads_as_scope_not_as_waiting():
    """A variant confirmed on two experiments only (the DDPG form in ``ad_confirm``) has no sparse λ=0 run, ever."""
    from shadowrl.report.reproduction import NOT_IN_SCOPE

    everywhere = {(e, s) for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}
    two = _variant("two", {(e, s): 0.9 for e in (DENSE, LAM2) for s in (0, 1, 2)})
    df = pd.DataFrame(_full("all", everywhere) + two).assign(return_mean=lambda d: 100 * d.goal_rate, final_distance=1.0, collision_rate=0.0)
    done = screening.claim_verdicts(df, NOT_IN_SCOPE).set_index("variant")
    lam0 = next(c for c in done.columns if "(λ=0)" in c)
    assert done.loc["two", lam0] == NOT_IN_SCOPE and done.loc["all", lam0] not in (NOT_IN_SCOPE, screening.STOPPED)
    # in the closed screen a variant the staged rule stopped has no run there because it was run no further
    stopped = screening.claim_verdicts(df, screening.STOPPED).set_index("variant")
    assert stopped.loc["two", lam0] == screening.STOPPED and stopped.loc["all", lam0] == done.loc["all", lam0]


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


def test_a_variant_that_cannot_reach_the_complete_leaders_k_is_out_of_reach():
    """The exact skip: at most k = 5 of 6 left cannot tie a complete leader at 6, whatever its missing runs show."""
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    one_of_two = _variant("one_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.5})
    two_of_two = _variant("two_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})
    rows = _full("leader", ranked) + one_of_two + two_of_two + _full(CONTROL, set())
    table = screening.summary(pd.DataFrame(rows), expected_runs=9).set_index("variant")
    assert table.loc["one_of_two", "stage"].startswith("out of reach (at most k = 5 of 6, below the complete leader's 6)")
    assert table.loc["two_of_two", "stage"].startswith("passed the probe (2 of 2)")  # can still tie at 6
    with pytest.raises(ValueError, match=r"still open: two_of_two\)"):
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
    two_of_two = _variant("two_of_two", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})  # can still tie the leader: open
    table = screening.summary(pd.DataFrame(rows + two_of_two), expected_runs=9)
    with pytest.raises(ValueError, match=f"the screen '{screening.SCREEN_PROFILE}' is closed"):  # `two_of_two` is still open
        findings.screening_findings(table, "note")
    text = findings.screening_findings(screening.summary(pd.DataFrame(rows), expected_runs=9), "note").data
    assert "Qualified for confirmation: `leader`." in text
    assert "Out of reach" in text and "`one_of_two`" in text
    assert "The screen is finished; its rule chose `leader` for confirmation" in text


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
                    "rest": {"store_prefix": True, "decision_noise": 0.4, "train_freq_unit": "episode", "obs_rescale": True},
                },
            }
        )
    )
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    dropped = {(DENSE, 0): 0.5, (LAM2, 0): 0.5}  # below π^b in both probe runs
    rows = _full("leader", ranked) + _variant("bern", dropped) + _variant("rest", dropped) + _full(CONTROL, set())
    # the closed screen finished every reading: one whose only variant has no runs (here `eta`) is an error
    with pytest.raises(ValueError, match="the screen is closed, yet no variant carrying reading '4 "):
        screening.readings_table(str(path), screening.summary(pd.DataFrame(rows), expected_runs=9))
    rows += _variant("eta", {(DENSE, 0): 0.9, (LAM2, 0): 0.5})  # passed the probe, at most k = 5 of 6: out of reach
    readings = screening.readings_table(str(path), screening.summary(pd.DataFrame(rows), expected_runs=9)).set_index("reading")
    assert len(readings) == 8
    done = "finished (measured, or excluded with its reason)"
    row = lambda n: readings.loc[next(r for r in readings.index if r.startswith(f"{n} "))]  # noqa: E731
    assert row(1)["variants (stage)"] == "bern (dropped at the probe)" and row(1)[done] == "yes: 1 of 1 variants"
    assert row(4)["variants (stage)"] == "eta (out of reach)" and row(4)[done] == "yes: 1 of 1 variants"
    assert row(6)["variants (stage)"] == row(7)["variants (stage)"] == "leader (complete, k = 6 of 6)"
    assert row(5)["variants (stage)"] == "rest (dropped at the probe)" and row(5)[done] == "yes: 1 of 1 variants"


def test_short_stage_words_for_the_figure():
    assert screening.short_stage("complete", "6 of 6") == "complete, k = 6 of 6"
    assert screening.short_stage("dropped at the probe (0 of 2 above π^b)", "0 of 2") == "dropped at the probe"
    assert screening.short_stage("control", "0 of 6") == "control"
    with pytest.raises(ValueError, match="the screen is closed"):  # no variant of the closed screen is left open
        screening.short_stage("passed the probe (2 of 2); stage 2: 4 of 9 runs", "4 of 4")
    assert screening.short_stage("out of reach (at most k = 5 of 6, below the complete leader's 6); not run further", "1 of 2") == "out of reach"


def test_the_role_of_each_confirmed_variant_is_read_from_the_finished_screen():
    ranked = {(e, s) for e in (DENSE, LAM2) for s in (0, 1, 2)}
    rows = _full("leader", ranked) + _full("runner_up", ranked - {(LAM2, 2)}) + _full(CONTROL, set())
    finished = screening.summary(pd.DataFrame(rows), expected_runs=9)
    with pytest.raises(ValueError, match="not finished"):  # an open screen gives no role: the confirmation reads the finished one
        variant_confirmation.confirmation_role(
            "leader", screening.summary(pd.DataFrame(rows + _variant("open", {(DENSE, 0): 0.9, (LAM2, 0): 0.9})), 9)
        )
    assert variant_confirmation.confirmation_role("leader", finished) == "the screen's choice"  # the runner-up's k (5) is below (6)
    assert variant_confirmation.confirmation_role("early", finished).startswith("confirmed early as the leader; not the screen's final choice")


def test_the_chooser_prints_the_screens_choice_which_is_the_confirmation_profile(capsys):
    """scripts/choose_ad_variants.py on the shipped screen: the rule's choice is what ``ad_confirm`` confirms."""
    import importlib.util
    import os

    from shadowrl.experiments import profiles

    spec = importlib.util.spec_from_file_location("choose", os.path.join(os.path.dirname(__file__), "..", "scripts", "choose_ad_variants.py"))
    choose = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(choose)
    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    assert choose.main(["--data-dir", data]) == 0
    out = capsys.readouterr().out
    assert out.startswith("73 of 198 runs of study 'ad_screen' are done; the staged screen is finished")
    assert out.rstrip().endswith(f"chosen for confirmation: {', '.join(profiles.load('ad_confirm').variants)}")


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
