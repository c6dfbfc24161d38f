"""Ensemble member models (model/member_models.py): which settings get the reduced member, its
fallbacks and errors, and an offline ensemble with it against the full-model members.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import yaml

from blade_strike_ros.cli import main as cli_main
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.dynamics import RK4_STABILITY_LIMIT, SimulationSettings
from blade_strike_ros.model.member_models import (
    REDUCED_MEMBERS,
    member_settings,
    member_simulator,
    not_validated_because,
)
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator
from blade_strike_ros.validation import member_model as mm


def test_auto_and_reduced_give_the_validated_member_for_the_default_options():
    qs = SimulationSettings()
    for choice in ("auto", "reduced"):
        got, used = member_settings(qs, choice)
        assert used == "reduced"
        assert (got.n_modes, got.dt_s, got.aero_stations) == (8, pytest.approx(0.01 / 3), 8)
        assert dataclasses.replace(got, n_modes=12, dt_s=None, aero_stations=16) == qs  # nothing else changes
    lb, used = member_settings(SimulationSettings(aero_model="leishman-beddoes"), "auto")
    assert used == "reduced" and (lb.n_modes, lb.aero_stations) == (8, 16)
    assert member_settings(qs, "full") == (qs, "full")


@pytest.mark.parametrize("change, field", [({"aero_model": "quasi-steady-linear"}, "aero model"),
                                           ({"n_modes": 10}, "n_modes"), ({"dt_s": 1e-3}, "dt_s"),
                                           ({"method": "modal-hinged"}, "method"),
                                           ({"include_torsion": False}, "include_torsion"),
                                           ({"aero_stations": 12}, "aero_stations")])
def test_other_model_options_keep_the_full_member_or_are_refused(change, field):
    settings = SimulationSettings(**change)
    assert field in not_validated_because(settings)
    assert member_settings(settings, "auto") == (settings, "full")
    with pytest.raises(ConfigError, match=f"--member-model reduced: not validated for {field}"):
        member_settings(settings, "reduced")
    with pytest.raises(ConfigError, match="--member-model: expected one of auto, full, reduced"):
        member_settings(settings, "half")


def test_the_reduced_step_is_inside_the_rk4_limit_of_its_modes_else_auto_keeps_the_full_model(h46_path, tmp_path):
    sim = BladeStrikeSimulator(load_rotor_config(h46_path))
    reduced, used = member_simulator(sim, "auto")
    assert used == "reduced" and reduced is not sim
    assert reduced.dt_s == pytest.approx(0.01 / 3)
    assert reduced.dt_s <= RK4_STABILITY_LIMIT / reduced.highest_modal_frequency_rad_s()
    # a rotor 100x stiffer in torsion: 8 modes reach ~1000 rad/s, limit ~2.6 ms < 10/3 ms
    data = yaml.safe_load(h46_path.read_text())
    data["hinge"]["pitch_link_stiffness_n_m_rad"]["value"] *= 100.0
    props = data["blade"]["properties"]
    props["torsion_stiffness_n_m2"] = [100.0 * float(x) for x in props["torsion_stiffness_n_m2"]]
    path = tmp_path / "stiff.yaml"
    path.write_text(yaml.safe_dump(data))
    stiff = BladeStrikeSimulator(load_rotor_config(path))
    kept, used = member_simulator(stiff, "auto")
    assert (kept, used) == (stiff, "full")
    with pytest.raises(ConfigError, match="RK4 stability limit"):
        member_simulator(stiff, "reduced")


def test_the_shipped_reduced_members_are_candidates_of_the_validation_study():
    labels = {c.label for c in mm.CANDIDATES}
    for m in REDUCED_MEMBERS.values():
        assert mm.Candidate(m.n_modes, m.dt_s, m.aero_stations).label in labels


def _ensemble(capsys, *extra: str) -> dict:
    args = ["simulate", "--wod-speed-kn", "40", "--wod-dir-deg", "90", "--gust", "linear", "--ensemble", "5",
            "--turbulence-intensity", "0.15", "--seed", "2", *extra, "--json"]
    assert cli_main(args) == 0
    return json.loads(capsys.readouterr().out)["ensemble"]


def test_simulate_ensemble_with_the_reduced_member_is_repeatable_and_within_the_bars_of_the_full_model(capsys):
    """The whole 25-s run-up (default options, where the reduced member is the default), 5 members:
    same seed, same result; every member within the study's 1-cm bar of its full-model run.
    """
    a = _ensemble(capsys)
    b = _ensemble(capsys, "--member-model", "reduced")
    full = _ensemble(capsys, "--member-model", "full")
    assert a["member_model"]["name"] == "reduced"
    assert (a["member_model"]["n_modes"], a["member_model"]["aero_stations"]) == (8, 8)
    assert a["member_model"]["dt_s"] == pytest.approx(0.01 / 3)
    assert full["member_model"] == {"name": "full", "n_modes": 12, "dt_s": 0.002, "aero_stations": 16,
                                    "validation": None}
    assert a["member_min_clearance_m"] == b["member_min_clearance_m"]
    assert a["member_max_downward_tip_deflection_m"] == b["member_max_downward_tip_deflection_m"]
    diff = np.abs(np.array(a["member_min_clearance_m"]) - np.array(full["member_min_clearance_m"]))
    assert diff.max() <= mm.THRESHOLDS.member_clearance_m
    assert np.ptp(full["member_min_clearance_m"]) > 10.0 * mm.THRESHOLDS.member_clearance_m  # the members differ


def test_simulate_refuses_the_reduced_member_for_options_it_was_not_validated_for(capsys):
    args = ["simulate", "--wod-speed-kn", "20", "--ensemble", "3", "--modes", "10", "--member-model", "reduced"]
    assert cli_main(args) == 2
    assert "--member-model reduced: not validated for n_modes 10" in capsys.readouterr().err


_CELL = ["--speeds-kn", "40", "--dirs-deg", "90", "--gust", "linear", "--ensemble", "3",
         "--turbulence-intensity", "0.15", "--seed", "2", "--workers", "1"]


def _envelope(capsys, *extra: str) -> dict:
    assert cli_main(["envelope", *_CELL, *extra, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_envelope_ensemble_cells_run_the_member_model_of_simulate_ensemble(capsys):
    """One ensemble cell (whole 25-s run-up, 3 members) per --member-model: ``auto`` (the default)
    is the explicit ``reduced`` cell exactly, each cell is simulate --ensemble's decision clearance
    on the same member model exactly, the reduced cell is within the validation's 1-cm bar of the
    full one, and the setup ids keep the two models apart."""
    auto, reduced, full = _envelope(capsys), _envelope(capsys, "--member-model", "reduced"), \
        _envelope(capsys, "--member-model", "full")
    assert auto["cases"] == reduced["cases"]
    assert auto["inputs"]["setup_id"] == reduced["inputs"]["setup_id"] != full["inputs"]["setup_id"]
    assert auto["inputs"]["member_model"]["name"] == "reduced" and auto["inputs"]["turbulence"]["member_model"] == "reduced"
    assert (auto["inputs"]["member_model"]["n_modes"], auto["inputs"]["member_model"]["aero_stations"]) == (8, 8)
    assert full["inputs"]["member_model"] == {"name": "full", "n_modes": 12, "dt_s": 0.002, "aero_stations": 16,
                                              "validation": None}
    (a,), (f,) = auto["cases"], full["cases"]
    assert (a["model"], f["model"]) == ("reduced", "full")
    common = ["--wod-speed-kn", "40", "--wod-dir-deg", "90", "--gust", "linear", "--ensemble", "3",
              "--turbulence-intensity", "0.15", "--seed", "2", "--json"]
    for cell, choice in ((a, "auto"), (f, "full")):
        assert cli_main(["simulate", *common, "--member-model", choice]) == 0
        sim = json.loads(capsys.readouterr().out)["ensemble"]
        assert cell["min_clearance_m"] == sim["decision_clearance_m"] and cell["safe"] == sim["safe"]
    assert abs(a["min_clearance_m"] - f["min_clearance_m"]) <= mm.THRESHOLDS.member_clearance_m
    assert abs(a["max_downward_tip_deflection_m"] - f["max_downward_tip_deflection_m"]) <= mm.THRESHOLDS.member_clearance_m


def test_envelope_ensemble_resume_keeps_the_member_models_apart(tmp_path, capsys):
    short = ["--duration-s", "2"]
    path = tmp_path / "cells.csv"
    first = _envelope(capsys, *short, "--csv", str(path))  # auto = reduced
    rows = path.read_text().splitlines()
    assert rows[0].endswith(",model") and rows[1].endswith(",reduced")
    again = _envelope(capsys, *short, "--csv", str(path), "--resume", "--member-model", "reduced")
    assert again["run"]["cases_resumed"] == 1 and again["cases"] == first["cases"]
    assert cli_main(["envelope", *_CELL, *short, "--csv", str(path), "--resume", "--member-model", "full"]) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "written for another setup" in err and "--member-model" in err


def test_envelope_refuses_the_reduced_member_where_it_is_not_validated(capsys):
    assert cli_main(["envelope", *_CELL, "--modes", "10", "--member-model", "reduced", "--duration-s", "1"]) == 2
    assert "--member-model reduced: not validated for n_modes 10" in capsys.readouterr().err
    assert cli_main(["envelope", *_CELL, "--aero-stations", "12", "--member-model", "reduced", "--duration-s", "1"]) == 2
    assert "--member-model reduced: not validated for aero_stations 12" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli_main(["envelope", *_CELL, "--member-model", "half"])
    assert "invalid choice: 'half'" in capsys.readouterr().err
    from blade_strike_ros.model.turbulent_runs import TurbulentCells

    with pytest.raises(ConfigError, match="member_model: expected 'full' or 'reduced'.*got 'auto'"):
        TurbulentCells(3, 1, 0.15, member_model="auto")
