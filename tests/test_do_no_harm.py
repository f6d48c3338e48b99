"""The do-no-harm choice rule (decision 0031 (docs/decisions/0031-do-no-harm-by-design.md)), read by report.do_no_harm.status from
synthetic per-seed rows: the verdict each candidate gets is the one the rule written before the runs gives."""

import pandas as pd
import pytest

from shadowrl.report import do_no_harm


def test_without_the_choice_runs_the_study_is_its_progress_line(tmp_path):
    """A data folder without the study (a smoke regeneration): its title and one line, nothing read, no table written."""
    from shadowrl.report.spec import write_study

    text = write_study(do_no_harm.STUDY, str(tmp_path / "data"), str(tmp_path / "figures"))
    assert text.endswith("\n\n`harm_choice`: 0 of 54 runs done; `python -m shadowrl sweep --profile harm_choice` resumes.\n")
    assert text.startswith("## Do no harm by design") and not (tmp_path / "figures" / "tables" / "harm_choice.csv").exists()


def _run(name, air, seed, reading="within noise", train_crashes=0, baseline_train_crashes=0, crash=0.3, baseline_crash=0.4):
    return {
        "candidate": name,
        "air": air,
        "seed": seed,
        "no_paired_loss": reading != "loss",
        "training_within_tolerance": train_crashes <= baseline_train_crashes,
        "gain": reading == "gain",
        "fewer_crashes": crash < baseline_crash,
        "train_crashes": train_crashes,
        "baseline_train_crashes": baseline_train_crashes,
    }


def _status(rows, halted=()):
    done = pd.DataFrame(rows, columns=list(_run("", "", 0)))
    halted = pd.DataFrame(list(halted), columns=["candidate", "air", "seed", "timesteps", "train_crashes", "baseline_train_crashes", "failed"])
    return {line.split("`")[1]: line for line in do_no_harm.status(done, halted)}


def test_a_candidate_that_gains_in_two_wind_seeds_and_harms_nowhere_would_pass_which_the_closed_study_never_saw():
    """The rule's pass (a paired gain in 2 of 3 wind seeds, fewer crashes in 3 of 3, harm nowhere) is recognised; in the
    closed study's runs no candidate passes, so rows where one does are not its runs: an error, not a sentence."""
    calm = [_run("floor", "calm", s) for s in (0, 1, 2)]
    wind = [_run("floor", "wind", 0, "gain"), _run("floor", "wind", 1, "gain"), _run("floor", "wind", 2)]
    with pytest.raises(ValueError, match="harm_choice is closed: in its runs no candidate passes, yet `floor` does"):
        _status(calm + wind)
    # one gain short of the rule's two, the same candidate is the safe rule
    assert _status(calm + wind[:1] + [_run("floor", "wind", s) for s in (1, 2)])["floor"].startswith("`floor`: safe without the gain")


def test_without_the_gain_a_harmless_candidate_is_the_safe_rule_and_says_why_it_cannot_pass():
    calm = [_run("floor", "calm", s) for s in (0, 1, 2)]
    wind = [_run("floor", "wind", s) for s in (0, 1, 2)]
    assert "safe without the gain" in _status(calm + wind)["floor"]
    # the study is closed: a harmless candidate with runs missing was passed over, after a safe one in the rule's order
    lines = _status(calm + wind + [_run("floor_mean", "calm", 0), _run("floor_mean", "wind", 0)])
    assert lines["floor_mean"].startswith("`floor_mean`: passed over, no harm in the 2 of its 6 choice runs made; the rule had chosen")
    assert "a paired gain in 0 of 1 seed, crash rate below π^b's in 1" in lines["floor_mean"]
    # with nothing chosen before it, missing runs are a state the closed study never reached: an error, not a sentence
    with pytest.raises(ValueError, match="harm_choice is closed"):
        _status(calm[:2] + wind[:2])


def test_harm_in_any_run_or_a_calm_seed_stopped_early_puts_a_candidate_out():
    # a paired loss (or regret over the tolerance) is a harm no finished run of the closed study did: an error, not a sentence
    with pytest.raises(ValueError, match="harm_choice is closed: its finished runs did harm by training crashes only, yet `floor` did otherwise"):
        _status([_run("floor", "calm", 0, reading="loss")])
    line = _status([_run("floor", "wind", 0, train_crashes=85, baseline_train_crashes=79)])["floor"]
    assert "85 training crashes against π^b's 79" in line
    line = _status([], halted=[("capped", "calm", 0, 34422, 1, 0, True)])["capped"]
    assert line == "`capped`: out, it did harm in calm seed 0 (stopped early: 1 training crash against π^b's 0)."


def _verdicts(**by_candidate):
    return pd.DataFrame(
        [
            {"candidate": c, "verdict": v, "runs": 6, "wind seeds": 3, "wind seeds with a paired gain": g, "wind seeds with fewer crashes": 3}
            for c, (v, g) in by_candidate.items()
        ]
    )


def test_the_outcome_is_read_in_the_rules_order():
    """The first harmless candidate is the safe rule (the shipped choice runs: `floor`, before `floor_mean`, whose other
    runs the rule therefore never needed); the study is closed, so a table where one passes, or none is safe, is an error."""
    safe = do_no_harm.outcome(_verdicts(a=("out", 0), b=("safe without the gain", 1), c=("safe without the gain", 0)))
    assert "The safe rule is `b`" in safe and "a paired gain in 1 of 3 wind seeds" in safe
    passed_over = do_no_harm.outcome(_verdicts(a=("out", 0), b=("safe without the gain", 0), c=("passed over", 0)))
    assert "The safe rule is `b`" in passed_over
    for table in (_verdicts(a=("out", 0), b=("passes", 2)), _verdicts(a=("out", 0), b=("out", 0))):
        with pytest.raises(ValueError, match="harm_choice is closed"):
            do_no_harm.outcome(table)


def test_the_outcome_names_the_safe_rule_and_its_wind_gains():
    table = _verdicts(a=("out", 0), b=("safe without the gain", 1))
    assert do_no_harm.outcome(table) == (
        "No candidate passes the gain. The safe rule is `b`, the first in the rule's order that did no harm in all 6 choice runs, "
        "with a paired gain in 1 of 3 wind seeds."
    )
