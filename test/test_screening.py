"""Screened envelope (``blade-strike envelope --screen``): a screening level first, full model near the criterion.

Checked against the full envelope of the same grid (the default model options, the whole
H-46 run-up, uniform gust alpha_w = 15 deg: the setup the screening level was validated on,
docs/validation.md "Screening levels: the clearance trajectory"): same verdicts, re-run cases
equal to the full ones, the others within the validated bound, the stopped ones unsafe and
stopped below the criterion minus the band; one pool equals the passes in one process; the two
models' cases, and pass 1 with and without stops, never share a setup id.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from blade_strike_ros.analysis.cases import CaseResult, EnvelopeSetup
from blade_strike_ros.analysis.envelope import envelope_from_cases, run_envelope
from blade_strike_ros.analysis.execution import interleaved
from blade_strike_ros.analysis.screening import (
    SCREEN_LEVELS,
    check_band,
    needs_full,
    run_screened_envelope,
    screen_level,
    screening_setup,
)
from blade_strike_ros.analysis.store import case_to_json, cases_from_json, read_cases_csv
from blade_strike_ros.cli import main
from blade_strike_ros.commands._grid import grid_from_options
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import GustModel
from blade_strike_ros.model.member_models import REDUCED_CLEARANCE_BOUND_M, REDUCED_MEMBERS
from blade_strike_ros.model.profiles import standard_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import SimulationSettings
from blade_strike_ros.validation.screen_trajectory import CHOSEN

GRID = ("30:45:5", "0:270:90")  # 16 cases spanning safe and unsafe
CLI_BASE = ["envelope", "--speeds-kn", "35,45", "--dirs-deg", "0,180", "--alpha-w-deg", "15", "--gust", "uniform",
            "--workers", "1", "--json"]


@pytest.fixture(scope="module")
def setup(h46_path: Path) -> EnvelopeSetup:
    """The validated setup: default settings, the whole run-up, uniform gust 15 deg."""
    rotor = load_rotor_config(h46_path)
    settings = SimulationSettings(record_interval_s=0.0, gust=GustModel("uniform", alpha_w_rad=math.radians(15.0)))
    return EnvelopeSetup(rotor, settings, standard_profile("run-up", rotor.nominal_rotor_speed_rad_s))


def _fields(c: CaseResult) -> tuple:
    return (c.min_clearance_m, c.max_downward_tip_deflection_m, c.time_of_min_clearance_s,
            c.time_of_max_downward_s, c.safe, c.strike)


@pytest.fixture(scope="module")
def full_grid(setup: EnvelopeSetup):
    """The full envelope of :data:`GRID` (one process) and a band that re-runs about 6 of its 16 cases."""
    grid = grid_from_options(*GRID)
    full = run_envelope(grid, setup, workers=1)
    margins = sorted(abs(c.min_clearance_m - full.criterion_m) for c in full.cases)
    return grid, full, max(REDUCED_CLEARANCE_BOUND_M, 0.5 * (margins[5] + margins[6]))


@pytest.mark.parametrize("stop", [True, False], ids=["stop", "whole-runs"])
def test_screened_verdicts_equal_the_full_envelope(setup: EnvelopeSetup, full_grid, stop: bool) -> None:
    grid, full, band = full_grid
    criterion = full.criterion_m
    seen: list[CaseResult] = []
    screened = run_screened_envelope(grid, setup, band, stop=stop, workers=2, on_case=seen.append)
    env = screened.envelope
    np.testing.assert_array_equal(env.safe_matrix(), full.safe_matrix())
    assert env.safe_area_fraction() == full.safe_area_fraction()
    np.testing.assert_array_equal(env.max_safe_speeds_m_s(), full.max_safe_speeds_m_s())
    assert screened.reduced_run == len(grid.points()) and 0 < screened.rerun < len(grid.points())
    assert screened.cases_full == screened.rerun and screened.cases_reduced == len(grid.points()) - screened.rerun
    by_point = {(c.speed_m_s, c.direction_rad): c for c in full.cases}
    reduced_of = {(c.speed_m_s, c.direction_rad): c for c in seen if c.model == "reduced"}
    assert len(reduced_of) == len(grid.points()) and len(seen) == len(grid.points()) + screened.rerun
    bound = REDUCED_CLEARANCE_BOUND_M
    for c in env.cases:
        point = (c.speed_m_s, c.direction_rad)
        whole = by_point[point]
        # a case is re-run exactly when its reduced clearance lies within the band
        assert (c.model == "full") == needs_full(reduced_of[point], criterion, band)
        if c.model == "full":  # the full model's own numbers
            assert _fields(c) == pytest.approx(_fields(whole), rel=0, abs=1e-12) and not c.truncated
        elif c.truncated:  # stopped below criterion - band: unsafe, its maxima those up to the stop
            assert stop and not c.safe and not whole.safe and c.min_clearance_m <= criterion - band
            assert c.min_clearance_m >= whole.min_clearance_m - bound
            assert c.max_downward_tip_deflection_m <= whole.max_downward_tip_deflection_m + bound
            assert c.time_of_min_clearance_s <= whole.time_of_min_clearance_s + 1.0 or c.min_clearance_m > whole.min_clearance_m
        else:  # the screening level, within the bound it is validated to (measured: sub-millimetre)
            assert abs(c.min_clearance_m - whole.min_clearance_m) <= bound
            assert abs(c.max_downward_tip_deflection_m - whole.max_downward_tip_deflection_m) <= bound
            assert abs(c.min_clearance_m - criterion) > band
    assert screened.cases_stopped == sum(1 for c in env.cases if c.truncated)
    assert (screened.cases_stopped > 0) == stop  # the grid's fast winds stop early
    # the reduced cases are the reduced model's (another discretisation, another setup id)
    assert any(abs(reduced_of[p].min_clearance_m - by_point[p].min_clearance_m) > 0 for p in reduced_of)
    ids = {setup.setup_id(), screening_setup(setup).setup_id(), screening_setup(setup, band).setup_id(),
           screening_setup(setup, 2 * band).setup_id()}
    assert len(ids) == 4


def test_one_pool_equals_the_passes_in_this_process(setup: EnvelopeSetup, full_grid) -> None:
    grid, _, band = full_grid
    pooled = run_screened_envelope(grid, setup, band, workers=2)
    alone = run_screened_envelope(grid, setup, band, workers=1)
    def plain(env):  # (the wall-time share differs)
        return [dataclasses.replace(c, wall_time_s=0.0) for c in env.cases]

    assert plain(pooled.envelope) == plain(alone.envelope)  # same cases, every other field, both models
    assert (pooled.rerun, pooled.reduced_run) == (alone.rerun, alone.reduced_run)
    # the pass-1 order deals the grid out over the batches: a permutation, each batch from the whole grid
    order = interleaved(264, 2)
    assert sorted(order) == list(range(264)) and order[:3] == [0, 10, 20]


def test_screen_levels_are_the_validated_ones(setup: EnvelopeSetup) -> None:
    # the quasi-steady level is the one the trajectory study's rounds chose; it may stop
    assert SCREEN_LEVELS["quasi-steady-nonlinear"] == CHOSEN
    level = screening_setup(setup, 0.02)
    assert (level.settings.n_modes, level.settings.dt_s, level.settings.aero_stations) == (4, 0.01, 6)
    assert level.stop_when_unsafe and level.stop_margin_m == 0.02 and level.stop_below_m() == setup.criterion() - 0.02
    # Leishman-Beddoes: its reduced ensemble member, whole runs (only its whole-run minimum is validated)
    lb = dataclasses.replace(setup, settings=dataclasses.replace(setup.settings, aero_model="leishman-beddoes"))
    member = REDUCED_MEMBERS["leishman-beddoes"]
    got = screening_setup(lb, 0.02)
    assert screen_level("leishman-beddoes") == (member, False) and not got.stop_when_unsafe
    assert (got.settings.n_modes, got.settings.dt_s, got.settings.aero_stations) == (
        member.n_modes, member.dt_s, member.aero_stations)


def test_stop_margin_is_checked_and_keys_the_setup(setup: EnvelopeSetup) -> None:
    for bad in (-0.01, math.nan, math.inf, 11.0, "2"):
        with pytest.raises(ConfigError, match="stop_margin: expected a finite margin in 0..10 m") as info:
            dataclasses.replace(setup, stop_when_unsafe=True, stop_margin_m=bad)
        assert info.value.field == "stop_margin"
    with pytest.raises(ConfigError, match="stop_margin: only with stop_when_unsafe"):
        dataclasses.replace(setup, stop_margin_m=0.02)
    stopped = dataclasses.replace(setup, stop_when_unsafe=True)
    margin = dataclasses.replace(stopped, stop_margin_m=0.02)
    assert margin.stop_below_m() == pytest.approx(setup.criterion() - 0.02) and stopped.stop_below_m() == setup.criterion()
    assert len({setup.setup_id(), stopped.setup_id(), margin.setup_id()}) == 3


def test_band_below_the_validated_bound_and_unvalidated_setups_are_refused(setup: EnvelopeSetup) -> None:
    for bad in (0.005, 0.0, -0.02, math.nan, math.inf, 11.0):
        with pytest.raises(ConfigError, match=r"screen_band: expected 10\.\.10000 mm") as info:
            check_band(bad)
        assert info.value.field == "screen_band"
    assert check_band(REDUCED_CLEARANCE_BOUND_M) == REDUCED_CLEARANCE_BOUND_M
    coarse = dataclasses.replace(setup, settings=dataclasses.replace(setup.settings, n_modes=3))
    with pytest.raises(ConfigError, match="screen: the reduced model is not validated for n_modes 3") as info:
        screening_setup(coarse)
    assert info.value.field == "screen"
    with pytest.raises(ConfigError, match="screen: not with stop_when_unsafe"):
        screening_setup(dataclasses.replace(setup, stop_when_unsafe=True))
    with pytest.raises(ConfigError, match="screen_band"):
        run_screened_envelope(grid_from_options("30", "0"), setup, 0.001, workers=1)


def test_model_column_round_trips_through_csv_and_json(tmp_path: Path) -> None:
    case = CaseResult(20.0, 0.5, 0.4, 1.8, True, False, 3.0, 0.1, model="reduced")
    assert cases_from_json({"cases": [case_to_json(case)]})[0].model == "reduced"
    assert cases_from_json({"cases": [case_to_json(dataclasses.replace(case, model="full"))]})[0].model == "full"
    with pytest.raises(ConfigError):
        cases_from_json({"cases": [case_to_json(case) | {"model": "coarse"}]})
    # a screened file read back (--compare, the envelope image): a point's full row supersedes its reduced one
    full = dataclasses.replace(case, min_clearance_m=0.1, safe=False, model="full")
    other = dataclasses.replace(case, direction_rad=1.5)
    for rows in ([case, full, other], [full, case, other]):
        env = envelope_from_cases(rows, 0.2032)
        assert sorted((c.direction_rad, c.model) for c in env.cases) == [(0.5, "full"), (1.5, "reduced")]


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else {}), captured.err


def test_cli_screen_stores_the_model_per_case_and_resumes_only_with_screen(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], h46_path: Path) -> None:
    cases_csv = tmp_path / "cases.csv"
    base = CLI_BASE + ["--config", str(h46_path)]
    code, full, _ = _cli(base, capsys)
    assert code == 0 and full["inputs"]["screen"] is None and {c["model"] for c in full["cases"]} == {"full"}
    # a band of 10 m re-runs every case: the stored file holds both passes, each under its model's setup id
    screen = base + ["--screen", "--screen-band-mm", "10000", "--csv", str(cases_csv)]
    code, out, _ = _cli(screen, capsys)
    assert code == 0
    info = out["inputs"]["screen"]
    assert info["band_m"] == 10.0 and info["reduced_model"] == {"n_modes": 4, "dt_s": 0.01, "aero_stations": 6}
    assert info["stop_below_criterion_minus_band"] is True and out["run"]["screen_stopped"] == 0  # (10 m below)
    assert info["reduced_setup_id"] != out["inputs"]["setup_id"] == full["inputs"]["setup_id"]
    assert out["run"]["screen_reduced_run"] == 4 and out["run"]["screen_rerun_full"] == 4
    assert [c["min_clearance_m"] for c in out["cases"]] == pytest.approx(
        [c["min_clearance_m"] for c in full["cases"]], rel=0, abs=1e-12)
    rows = list(csv.DictReader(cases_csv.open()))
    assert len(rows) == 8
    ids = {"full": out["inputs"]["setup_id"], "reduced": info["reduced_setup_id"]}
    assert all(r["setup_id"] == ids[r["model"]] for r in rows)
    assert sorted(r["model"] for r in rows) == ["full"] * 4 + ["reduced"] * 4
    # a screened file is never resumed as a full-model one (the reduced rows' setup id differs)
    code, _, err = _cli(base + ["--csv", str(cases_csv), "--resume"], capsys)
    assert code == 2 and "--resume:" in err
    with pytest.raises(ConfigError, match="another setup"):
        read_cases_csv(cases_csv, ids["full"])
    # only the reduced rows kept (an interrupted screen): the resume runs pass 2 only
    lines = cases_csv.read_text().splitlines()
    cases_csv.write_text("\n".join([lines[0], *(line for line in lines[1:] if line.endswith(",reduced"))]) + "\n")
    code, again, _ = _cli(screen + ["--resume"], capsys)
    assert code == 0 and again["run"]["screen_reduced_run"] == 0 and again["run"]["screen_rerun_full"] == 4
    assert again["run"]["cases_resumed"] == 4 and {c["model"] for c in again["cases"]} == {"full"}
    assert [c["min_clearance_m"] for c in again["cases"]] == [c["min_clearance_m"] for c in out["cases"]]


def test_cli_screen_errors_name_the_option(capsys: pytest.CaptureFixture[str], h46_path: Path) -> None:
    base = CLI_BASE + ["--config", str(h46_path)]
    for extra, message in ((["--screen", "--screen-band-mm", "5"], "--screen-band-mm: expected 10..10000 mm, got 5 mm"),
                           (["--screen-band-mm", "30"], "--screen-band-mm: needs --screen"),
                           (["--screen", "--modes", "3"], "--screen: the reduced model is not validated for n_modes 3"),
                           (["--screen-whole-runs"], "--screen-whole-runs: needs --screen"),
                           (["--screen", "--stop-when-unsafe"], "--screen: not with stop_when_unsafe")):
        code, _, err = _cli(base + extra, capsys)
        assert code == 2 and message in err, err


def test_cli_screen_stops_store_truncated_rows_that_resume_only_with_the_same_stop(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], h46_path: Path) -> None:
    cases_csv = tmp_path / "cases.csv"
    base = CLI_BASE + ["--config", str(h46_path), "--speeds-kn", "35,60", "--csv", str(cases_csv)]
    code, out, _ = _cli(base + ["--screen"], capsys)
    assert code == 0 and out["inputs"]["screen"]["stop_below_criterion_minus_band"] is True
    rows = list(csv.DictReader(cases_csv.open()))
    stopped = [r for r in rows if r["truncated"] == "1"]
    assert out["run"]["screen_stopped"] == len(stopped) == out["run"]["cases_truncated"] > 0  # 60 kn stops
    crit = out["criterion_m"]
    for r in stopped:  # pass 1's rows, unsafe, stopped at least the band below the criterion
        assert r["model"] == "reduced" and r["safe"] == "0" and float(r["min_clearance_m"]) <= crit - 0.02
    # the same screen resumes with nothing left to run; whole runs are another setup (refused)
    code, again, _ = _cli(base + ["--screen", "--resume"], capsys)
    assert code == 0 and again["run"]["screen_reduced_run"] == 0 and again["run"]["screen_rerun_full"] == 0
    assert again["cases"] == out["cases"]
    code, _, err = _cli(base + ["--screen", "--screen-whole-runs", "--resume"], capsys)
    assert code == 2 and "another setup" in err, err
