"""Study data for the report: the db tables behind it, withdrawn/excluded left out and counted, `hallway analyze`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sqlmodel import Session

import db
from analysis.report import OUTCOMES, render_html
from server.cli import COMMAND_MODULES, main
from server.study.report_data import report_tables, study_fingerprint, study_report
from tests.db.fixtures import BACKENDS, module_database
from tests.server.report_study import build_report_study


@pytest.fixture(scope="module", params=BACKENDS)
def report_db(request, tmp_path_factory):
    """One database per backend for the module: the tests build their studies side by side in it."""
    engine = module_database(request, tmp_path_factory.mktemp("report"))
    yield engine
    engine.dispose()


@pytest.fixture
def session(report_db):
    with Session(report_db, expire_on_commit=False) as session:
        yield session


@pytest.fixture(scope="module")
def built(report_db):
    """The Study 1 run the read-only tests share (a test that changes a study builds its own)."""
    with Session(report_db, expire_on_commit=False) as session:
        return build_report_study(session, n_completed=4, seed=1)


def test_tables_hold_included_participants_with_scores_and_measures(session, built):
    t = report_tables(session, built.study_id)
    assert sorted(set(t.trials["participant"])) == built.completed
    assert len(t.trials) == 4 * 5
    assert set(t.trials["condition"]) == {"GL", "PL", "DPL", "SM", "NL"}
    assert sorted(t.trials.groupby("participant")["position"].apply(sorted).iloc[0]) == [1, 2, 3, 4, 5]
    # RoSAS competence is the mean of six 1-9 items, TLX subscales are raw ticks, L1/L2 1-7
    assert t.trials["competence"].between(1, 9).all() and t.trials["competence"].notna().all()
    assert t.trials["tlx_mental"].between(1, 21).all()
    assert t.trials["l1"].between(1, 7).all()
    assert t.trials["human_aa_m_s2"].notna().all() and (t.trials["human_aa_m_s2"] > 0).all()
    assert t.trials["measures_error"].isna().all()
    people = t.participants.set_index("code")
    assert people.loc[built.withdrawn, "status"] == "withdrawn" and not people.loc[built.withdrawn, "included"]
    assert people.loc[built.excluded, "reason"] == "walked outside the tracked area"
    assert people["included"].sum() == 4
    assert set(t.encounters["participant"]) == set(built.completed)
    assert len(t.encounters) == 20 * 3 and t.encounters["follows_convention"].dtype == bool
    assert set(t.positions["agent"]) == {"robot", "human"}
    # subsampled to about 10 Hz: a 37 s trial gives some 370 samples per agent
    per_trial = t.positions.groupby(["participant", "condition", "agent"]).size()
    assert per_trial.between(300, 450).all()


def test_report_from_the_database(session, built, tmp_path):
    wanted = ("competence", "human_aa_m_s2", "conflict_resolution_time_s")
    report = study_report(session, built.study_id, outcomes=[o for o in OUTCOMES if o.column in wanted])
    data = report.data
    summary = data["data_summary"]
    assert summary["participants"]["included"] == 4 and summary["participants"]["excluded"] == 2
    assert {r["code"] for r in summary["participants"]["excluded_list"]} == {built.withdrawn, built.excluded}
    within = data["within"][0]["outcomes"]
    assert within["competence"]["model"]["n_obs"] == 20 and within["competence"]["model"]["n_groups"] == 4
    # the hand-built encounters keep the comfort clearance short of 0.8 m: a constant outcome, named
    assert "no variation to model" in within["conflict_resolution_time_s"]["error"]
    # GL was answered lowest, SM highest
    emm = {r["level"]: r["emmean"] for r in within["competence"]["emmeans"]}
    assert emm["SM"] > emm["GL"]
    assert data["conventions"][0]["group"] == "all" and data["conventions"][0]["n"] == 60
    from analysis import write_report

    paths = write_report(report, tmp_path)
    assert (tmp_path / "figures" / "density_all.png").stat().st_size > 1000
    assert "walked outside the tracked area" in paths["html"].read_text()


def test_study_2_report_from_the_database(session):
    built = build_report_study(session, n_completed=8, seed=3, name="Study 2 report test", study_2=True)
    t = report_tables(session, built.study_id)
    assert t.study["between_factor"] == {"name": "distraction", "levels": ["none", "distraction"]}
    assert t.trials.groupby("between_level")["participant"].nunique().to_dict() == {"distraction": 4, "none": 4}
    wanted = ("competence", "tlx_mental", "human_aa_m_s2")
    outcomes = [o for o in OUTCOMES if o.column in wanted]
    data = study_report(session, built.study_id, outcomes=outcomes, figures=False).data
    assert [b["level"] for b in data["within"]] == ["none", "distraction"]
    assert data["between"]["factor"] == "distraction" and data["between"]["shared_algorithms"] == ["DPL", "SM", "NL"]
    assert data["between"]["interaction"]["competence"]["df"] == 2
    assert data["between"]["manipulation_checks"]["tlx_mental"]["n_a"] == 4  # participant means
    assert {r["by"] for r in data["conventions"]} == {"distraction=none", "distraction=distraction"}


def test_fingerprint_changes_when_a_participant_is_withdrawn(session):
    from server.study import participants as enrolment
    from server.study.participants import get_participant_by_code

    built = build_report_study(session, n_completed=2, seed=1, name="Fingerprint test study")
    before = study_fingerprint(session, built.study_id)
    assert study_fingerprint(session, built.study_id) == before
    pid = get_participant_by_code(session, built.study_id, "P002").id
    enrolment.withdraw_participant(session, pid, actor="experimenter", reason="changed their mind")
    assert study_fingerprint(session, built.study_id) != before
    assert "P002" not in set(report_tables(session, built.study_id).trials["participant"])


def test_analyze_is_a_registered_command():
    assert "server.cli.analyze" in COMMAND_MODULES


def test_hallway_analyze_writes_the_report(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'lab.sqlite3'}"
    engine = db.open_database(url)
    with db.session_scope(engine) as session:
        built = build_report_study(session, n_completed=3, seed=2, name="CLI study")
    engine.dispose()
    out = tmp_path / "report"
    assert main(["analyze", "CLI study", "--out", str(out), "--database-url", url]) == 0
    printed = capsys.readouterr().out
    assert "CLI study: 3 participants, 15 trials" in printed
    assert f"{built.withdrawn} (withdrawn: asked to stop)" in printed
    data = json.loads((out / "report.json").read_text())
    assert data["study"]["name"] == "CLI study"
    assert np.isfinite(data["within"][0]["outcomes"]["human_aa_m_s2"]["emmeans"][0]["emmean"])
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert "emm_all_competence.svg" in figures and "emm_all_competence.png" in figures
    assert all((out / "figures" / name).stat().st_size > 0 for name in figures)


def test_hallway_analyze_names_an_unknown_study(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'lab.sqlite3'}"
    db.open_database(url).dispose()
    assert main(["analyze", "No such study", "--out", str(tmp_path / "r"), "--database-url", url]) == 1
    assert "No such study" in capsys.readouterr().err


def test_hallway_analyze_a_study_without_data_explains(tmp_path, capsys):
    from server.study.presets import seed_demo_studies

    url = f"sqlite:///{tmp_path / 'lab.sqlite3'}"
    engine = db.open_database(url)
    with db.session_scope(engine) as session:
        seed_demo_studies(session, actor="test")
    engine.dispose()
    assert main(["analyze", "1", "--out", str(tmp_path / "r"), "--database-url", url, "--no-figures"]) == 0
    printed = capsys.readouterr().out
    assert "0 participant(s) with completed trials; the models need at least 2" in printed
    assert "0/15 outcome models fitted" in printed


def test_the_report_has_the_sensitivity_checks_on_participant_means(session, built):
    report = study_report(session, built.study_id, figures=False)
    sensitivity = report.data["sensitivity"]
    crt = sensitivity["conflict_resolution_time_s"]
    assert [level["value"] for level in crt["levels"]] == [0.6, 0.7, 0.8, 0.9, 1.0]
    assert crt["parameter"] == "d_c" and crt["headline"] == 0.8
    headline = next(level for level in crt["levels"] if level["value"] == 0.8)
    assert headline["same_ranking_as_headline"] and set(headline["means"]) == {"GL", "PL", "DPL", "SM", "NL"}
    assert crt["stable"] == all(level["same_ranking_as_headline"] for level in crt["levels"])
    r_robot = sensitivity["robot_responsibility"]
    assert [level["value"] for level in r_robot["levels"]] == [0.35, 0.45, 0.55]
    assert "participant" in crt["unit_of_analysis"]
    page = render_html(report, {})
    assert "Sensitivity checks" in page and "d_c = 0.60" in page
