"""The screening-level trajectory study (validation/screen_trajectory.py): its comparison and its runs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from blade_strike_ros.analysis.cases import EnvelopeCase, EnvelopeSetup, run_envelope_case
from blade_strike_ros.model.environment import GustModel, WindOverDeck
from blade_strike_ros.model.member_models import MemberModel
from blade_strike_ros.model.profiles import standard_profile, truncate_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import SimulationSettings
from blade_strike_ros.validation import screen_trajectory as st


def _traj(running: list[float], clearance: list[float], final: float, tip: float = 1.0) -> dict:
    n = len(running)
    return {"check_s": [0.25 * (k + 1) for k in range(n)], "running_min_m": running,
            "sample_s": [0.01 * k for k in range(len(clearance))], "clearance_m": clearance,
            "min_clearance_m": final, "max_downward_tip_deflection_m": tip}


def test_compare_measures_the_running_minimum_and_the_clearance_and_judges_the_stop() -> None:
    full = _traj([0.5, 0.3, 0.3, 0.25], [0.6, 0.5, 0.3, 0.9], 0.25)
    level = _traj([0.5, 0.31, 0.29, 0.26], [0.6, 0.45, 0.32, 0.7], 0.26, tip=1.002)
    got = st.compare_trajectories(level, full, criterion_m=0.2, band_m=0.02)
    assert got["running_min_error_m"] == pytest.approx(0.01)
    assert got["clearance_error_m"] == pytest.approx(0.2) and got["clearance_error_at_s"] == pytest.approx(0.03)
    assert got["full_clearance_there_above_min_m"] == pytest.approx(0.9 - 0.25)
    assert got["final_error_m"] == pytest.approx(0.01) and got["tip_error_m"] == pytest.approx(0.002)
    assert got["stops_at_s"] is None and not got["unsound"]  # never at or below 0.18 before the end
    # a level that dips below criterion - band at the second check stops there; unsound when the full run is safe
    dip = _traj([0.5, 0.17, 0.17, 0.17], [0.6, 0.17, 0.3, 0.9], 0.17)
    got = st.compare_trajectories(dip, full, criterion_m=0.2, band_m=0.02)
    assert got["stops_at_s"] == pytest.approx(0.5) and got["unsound"]
    # the last check is the run's end: no stop there
    late = _traj([0.5, 0.3, 0.3, 0.1], [0.6, 0.5, 0.3, 0.1], 0.1)
    assert st.compare_trajectories(late, full, criterion_m=0.2, band_m=0.02)["stops_at_s"] is None


def test_the_chunked_run_is_the_one_piece_run(h46_path: Path) -> None:
    rotor = load_rotor_config(h46_path)
    settings = SimulationSettings(record_interval_s=0.0, gust=GustModel("uniform", alpha_w_rad=math.radians(15.0)))
    profile = truncate_profile(standard_profile("run-up", rotor.nominal_rotor_speed_rad_s), 1.5)
    wind = WindOverDeck(20.0, math.radians(60.0))
    for level in (None, st.CHEAPER):
        s = settings if level is None else level.apply(settings)
        traj = st.trajectory(rotor, s, profile, wind)
        whole = run_envelope_case(EnvelopeCase(EnvelopeSetup(rotor, s, profile), wind.speed_m_s, wind.direction_rad))
        assert traj["min_clearance_m"] == whole.min_clearance_m
        assert traj["max_downward_tip_deflection_m"] == whole.max_downward_tip_deflection_m
        # one check every 0.25 s, running minimum non-increasing and ending at the whole run's minimum
        assert traj["check_s"] == pytest.approx([0.25 * (k + 1) for k in range(6)])
        assert np.all(np.diff(traj["running_min_m"]) <= 0.0) and traj["running_min_m"][-1] == whole.min_clearance_m
        # a clearance sample every 10 ms from the start, none below the running minimum of the end
        assert len(traj["sample_s"]) == 151 and traj["sample_s"][-1] == pytest.approx(1.5)
        assert min(traj["clearance_m"]) >= whole.min_clearance_m - 1e-12
    assert dataclasses.asdict(st.CHEAPER) == {"n_modes": 6, "dt_s": 5e-3, "aero_stations": 8}


def test_rounds_choose_the_cheapest_candidate_passing_every_bar() -> None:
    ref, a, b, c = (MemberModel(8, 0.01 / 3, 8), MemberModel(6, 5e-3, 8), MemberModel(4, 1e-2, 8),
                    MemberModel(4, 1e-2, 6))

    def v(run: float, whole: float, cpu: float) -> dict:
        return {"running_min_error_max_m": run, "final_error_max_m": whole, "pass1_cpu_s": cpu}

    verdicts = {st.label(ref): v(0.001, 0.0004, 5.0), st.label(a): v(0.004, 0.001, 3.6),
                st.label(b): v(0.0085, 0.004, 2.5), st.label(c): v(0.011, 0.005, 2.2)}
    rounds = (st.Round(ref, (a,), st.Bars()), st.Round(a, (b, c), st.Bars(min_speed_up=1.2)))
    rows, chosen = st.choose(rounds, verdicts)
    assert chosen == st.label(b)  # c is cheaper but misses the running-minimum bar
    assert [x["passes"] for x in rows[1]["candidates"]] == [True, False] and rows[0]["chosen"] == st.label(a)
    assert rows[1]["candidates"][0]["speed_up"] == pytest.approx(3.6 / 2.5)
    # a round nobody passes keeps the previous choice
    _, kept = st.choose((rounds[0], st.Round(a, (b,), st.Bars(min_speed_up=2.0))), verdicts)
    assert kept == st.label(a)
    # the shipped outcome of the study's rounds is the screen's level
    assert st.CHOSEN == MemberModel(4, 1e-2, 6) and st.ROUNDS[-1].candidates[-1] == st.CHOSEN
