"""The paper's readings at the paper's budget (issue 50, item 4; decision 0045): the study says how many of its runs
are done and which command resumes them, and judges each literal claim by its own rule once its experiments are in."""

from __future__ import annotations

import os

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, paper_budget, spec
from shadowrl.report.common import paper_curves_or_none
from shadowrl.report.reproduction import CLAIMS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")
PROFILE_EXPERIMENTS = set(profiles.load(paper_budget.PROFILE).experiments)
LITERAL = [s for s in CLAIMS if s.reading == "literal" and set(s.experiments) <= PROFILE_EXPERIMENTS]


def test_before_its_runs_are_in_the_study_states_its_rules_its_progress_and_the_command_that_resumes_it(tmp_path):
    text = spec.write_study(paper_budget.STUDY, str(tmp_path / "data"), str(tmp_path / "figures"), prof=profiles.load("reduced"))
    assert "`paper_budget`: 0 of 15 runs done; `python -m shadowrl sweep --profile paper_budget` resumes." in text
    assert "with 3 of 3 seeds to hold" in text and "No claim has all its experiments in yet." in text


def test_each_literal_claim_of_claims_3_to_8_is_judged_on_three_seeds_once_its_experiments_are_in(tmp_path, monkeypatch):
    """The shipped 10⁵-step runs of seeds 0-2 stand in for the paper's-budget runs: every claim the profile serves gets
    a row, judged on 3 seeds by its own rule, with the paper's value at the runs' step."""
    assert len(LITERAL) == 6  # claims 3-8 in the paper's reading
    experiments = sorted(PROFILE_EXPERIMENTS)
    ev = analysis.load_eval("reduced", experiments, DATA)
    tr = analysis.load_train("reduced", experiments, DATA)
    monkeypatch.setattr(paper_budget, "runs", lambda data_dir: (ev[ev.seed < 3], tr[tr.seed < 3]))
    values = paper_budget.fill(DATA, str(tmp_path), curves=paper_curves_or_none(DATA))
    claims = pd.read_csv(tmp_path / "tables" / "paper_budget_claims.csv")
    assert list(claims.claim) == [s.claim for s in LITERAL]
    assert claims["seeds where it holds"].str.match(r"^[0-3] of 3").all()
    assert set(claims.verdict) <= {"reproduced", "partly", "contradicted", "not reproduced", "not testable at this budget"}
    held = claims["seeds where it holds"].str[0].astype(int)
    assert not ((claims.verdict == "reproduced") & (held < 3)).any()  # 3 of 3 to hold with 3 seeds
    band = pd.read_csv(tmp_path / "tables" / "paper_budget_agent_alone.csv")
    assert list(band.seed) == [0, 1, 2] and set(band.position) <= {"in", "below", "above"}
    assert "No claim" not in values["claims"] and values["rules"].count("\n") == 5
