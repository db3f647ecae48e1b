"""A tiny-budget calibration end to end on a local Ray: proposals simulated, a preset stored with its report."""

from __future__ import annotations

import json
import math

import pytest

from controller import load_population
from server.cli import main
from server.virtual.calibration import CELL_CAP, cell_means, fit_table, loss


def test_a_tiny_calibration_stores_a_versioned_preset_with_its_fit_report_and_plot(tmp_path, capsys):
    code = main(
        [
            "calibrate",
            "--budget",
            "2",
            "--participants",
            "1",
            "--traversals",
            "1",
            "--strategies",
            "SM,NL",
            "--workers",
            "2",
            "--preset-dir",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    stored = json.loads((tmp_path / "population-v1.json").read_text())
    assert out["preset"].endswith("population-v1.json") and (tmp_path / "population-v1.history.png").stat().st_size > 0
    assert stored["population"]["version"] == "v1"
    assert len(stored["fit"]["history"]) == 2 and all(math.isfinite(h["loss"]) for h in stored["fit"]["history"])
    sm = next(c for c in stored["fit"]["cells"] if c["strategy"] == "SM" and c["measure"].startswith("conflict"))
    assert sm["target"] == 1.63 and sm["ci"] == [1.29, 1.96]
    # The simulator draws from the newest preset of a directory; its medians are the best proposal's.
    population = load_population(directory=tmp_path)
    assert population.version == "v1"
    assert population.median["attention"] == pytest.approx(
        min(stored["fit"]["history"], key=lambda h: h["loss"])["params"]["attention"]
    )


def test_a_confirmed_calibration_keeps_the_proposal_best_on_the_held_out_panel(tmp_path, capsys):
    args = ["calibrate", "--budget", "3", "--participants", "1", "--traversals", "1", "--strategies", "SM,NL"]
    code = main([*args, "--workers", "2", "--confirm", "2", "--preset-dir", str(tmp_path)])
    assert code == 0
    fit = json.loads((tmp_path / "population-v1.json").read_text())["fit"]
    record = fit["confirmation"]
    assert record["participants"] == 2 and record["seed"] == 1, "defaults: twice the panel, the next seed"
    ranked = sorted(fit["history"], key=lambda h: h["loss"])[:2]
    assert [row["trial"] for row in record["proposals"]] == [h["trial"] for h in ranked]
    kept = min(record["proposals"], key=lambda row: row["held_out_loss"])
    assert record["kept_trial"] == kept["trial"] and fit["best_loss"] == pytest.approx(kept["held_out_loss"])
    assert fit["cells_in_ci"] == kept["held_out_cells_in_ci"], "the stored cells are the held-out panel's"
    params = next(h for h in fit["history"] if h["trial"] == kept["trial"])["params"]
    assert load_population(directory=tmp_path).median["attention"] == pytest.approx(params["attention"])


def test_a_confirmation_on_the_search_panel_or_beyond_the_budget_is_refused_by_name(tmp_path, capsys):
    base = ["calibrate", "--budget", "2", "--workers", "1", "--preset-dir", str(tmp_path)]
    assert main([*base, "--confirm", "1", "--confirm-seed", "0"]) == 2
    assert "confirm-seed must differ from seed" in capsys.readouterr().err
    assert main([*base, "--confirm", "3"]) == 2
    assert "confirm must be an integer in [0, budget=2]" in capsys.readouterr().err
    assert main([*base, "--confirm", "1", "--confirm-participants", "0"]) == 2
    assert "confirm-participants must be an integer in [1, 1000], got 0" in capsys.readouterr().err
    assert not list(tmp_path.iterdir()), "nothing stored"


def test_the_loss_is_zero_on_the_paper_means_and_grows_off_them():
    from server.virtual.targets import STUDY1

    exact = {m: {s: v[0] for s, v in cells.items()} for m, cells in STUDY1.items()} | {"walking_speed": {"all": 1.11}}
    assert loss(exact) == pytest.approx(0.0)
    off = {
        **exact,
        "conflict_resolution_time_s": {**exact["conflict_resolution_time_s"], "SM": 1.63 + (1.96 - 1.29) / 2},
    }
    assert loss(off) == pytest.approx(1.0, rel=1e-6), "one CI half-width off = 1"
    assert sum(row["inside_ci"] for row in fit_table(exact)) == 10
    far = {**exact, "robot_responsibility": {**exact["robot_responsibility"], "SM": 0.9, "GL": math.nan}}
    assert loss(far) == pytest.approx(2 * CELL_CAP), "an unreachable or missing cell adds at most CELL_CAP"


def test_cell_means_leave_out_trials_without_a_measure():
    rows = [
        {"strategy": "SM", "conflict_resolution_time_s": 1.0, "robot_responsibility": math.nan, "walking_speed": 1.0},
        {"strategy": "SM", "conflict_resolution_time_s": 2.0, "robot_responsibility": 0.2, "walking_speed": 1.2},
    ]
    rows[0]["conflict_share"], rows[1]["conflict_share"] = 0.0, 0.5
    means = cell_means(rows)
    assert means["conflict_resolution_time_s"]["SM"] == 1.5 and means["robot_responsibility"]["SM"] == 0.2
    assert means["walking_speed"]["all"] == pytest.approx(1.1)
    assert means["conflict_share"]["SM"] == pytest.approx(0.25)
    sm = next(r for r in fit_table(means) if r["measure"] == "robot_responsibility" and r["strategy"] == "SM")
    assert sm["encounters_in_conflict"] == 0.25


def test_confirm_refuses_to_keep_more_proposals_than_the_search_made():
    from server.virtual.calibration import Calibration, confirm

    base = load_population()
    search = Calibration(base, 1.0, {}, [{"trial": 0, "loss": 1.0, "params": {}}])
    for keep in (0, 2):
        with pytest.raises(ValueError, match=r"keep must be an integer in \[1, 1\]"):
            confirm(None, search, base=base, keep=keep, participants=2, traversals=1, seed=1)


def test_contacts_count_in_the_strategy_where_people_touch_the_robot_most():
    from server.virtual.targets import STUDY1

    def trial(strategy: str, separation: float) -> dict:
        return {"strategy": strategy, "walking_speed": 1.11, "min_separation": separation}

    rows = [trial("PL", 0.12), trial("PL", 0.9), *(trial(s, 0.9) for s in ("SM", "SM", "NL", "NL"))]
    contact = cell_means(rows)["contact"]
    assert contact["share"] == pytest.approx(1 / 6) and contact["worst_strategy"] == pytest.approx(0.5)
    assert contact["by_strategy"] == {"NL": 0.0, "PL": 0.5, "SM": 0.0}
    exact = {m: {s: v[0] for s, v in cells.items()} for m, cells in STUDY1.items()} | {"walking_speed": {"all": 1.11}}
    assert loss({**exact, "contact": contact}) == pytest.approx(400.0 * 0.5), "PL's half, not a sixth overall"


def test_bad_budget_is_refused_by_name(tmp_path, capsys):
    assert main(["calibrate", "--budget", "0", "--preset-dir", str(tmp_path), "--workers", "1"]) == 2
    assert "budget must be" in capsys.readouterr().err


def test_the_fitted_robot_lag_travels_with_the_population_into_every_simulated_trial(tmp_path):
    from dataclasses import replace

    from controller.people.population import Population, load_population, save_population
    from server.virtual.calibration import candidate, panel_specs

    fitted = candidate(Population(), {"comfort_mpd": 0.8, "robot_lag": 0.25})
    assert fitted.median["comfort_mpd"] == 0.8 and fitted.robot_lag == 0.25
    save_population(fitted, {"note": "test"}, tmp_path)
    stored = load_population("v1", tmp_path)
    assert stored.robot_lag == 0.25
    specs = panel_specs(stored, participants=2, strategies=("SM", "NL"), traversals=1, seed=0)
    assert {s.actuation_lag for s in specs} == {0.25}
    with pytest.raises(ValueError, match="robot_lag"):
        replace(stored, robot_lag=0.9)


def test_a_search_starts_from_a_named_preset_or_population_file_and_refuses_anything_else(tmp_path):
    from controller.people.population import Population, save_population
    from server.cli.calibrate import base_population

    save_population(Population().with_median(comfort_mpd=0.7), {"note": "test"}, tmp_path)
    assert base_population("v1", tmp_path).median["comfort_mpd"] == 0.7
    assert base_population(None, tmp_path).version == "v1"
    loose = tmp_path / "start.json"
    loose.write_text(json.dumps(Population(robot_lag=0.2).to_dict()))
    assert base_population(str(loose), tmp_path).robot_lag == 0.2
    with pytest.raises(ValueError, match="base must be"):
        base_population(str(tmp_path / "missing.json"), tmp_path)
    with pytest.raises(ValueError, match="population must be one of"):
        base_population("v9", tmp_path)
