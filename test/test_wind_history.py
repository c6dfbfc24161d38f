"""Time-varying wind (model/wind_history.py) through both paths, and the look-ahead's roll sinusoid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import (
    KNOT_M_S,
    GustModel,
    ShipRoll,
    WindOverDeck,
    ship_vector_from_wod,
    wod_from_ship_vector,
)
from blade_strike_ros.model.profiles import constant_profile, remaining_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import (
    BladeStrikeSimulator,
    RotorInputs,
    SimulationSettings,
    predict,
)
from blade_strike_ros.model.wind_history import WindHistory, wind_vector

WIND = WindOverDeck(40.0 * KNOT_M_S, math.radians(60.0), 0.5)
ROLL = ShipRoll(math.radians(5.0), 6.0, 0.3, 8.0)


@pytest.fixture(scope="module")
def rotor(h46_path):
    return load_rotor_config(h46_path)


def _varying() -> WindHistory:
    """A gusty, veering history: 25 to 45 kn, direction 40 to 110 deg, up- and down-flow."""
    t = np.linspace(0.0, 1.0, 9)
    speed = (35.0 + 10.0 * np.sin(7.0 * t)) * KNOT_M_S
    direction = np.radians(40.0 + 70.0 * t)
    wods = [WindOverDeck(float(v), float(d), float(0.8 * np.cos(5.0 * ti))) for v, d, ti in zip(speed, direction, t)]
    return WindHistory(t, np.array([ship_vector_from_wod(w) for w in wods]))


def test_interpolation_is_linear_in_the_ship_frame_and_held_at_the_ends():
    hist = WindHistory([0.0, 2.0], [[-10.0, 0.0, 0.0], [0.0, 10.0, 1.0]])
    np.testing.assert_allclose(hist.ship_vector(0.5), [-7.5, 2.5, 0.25])
    mid = hist.at(1.0)  # (-5, 5, 0.5): 7.07 m/s from 45 deg (bow to starboard quarter)
    assert mid.speed_m_s == pytest.approx(math.sqrt(50.0))
    assert mid.direction_rad == pytest.approx(math.radians(45.0))
    assert mid.vertical_m_s == pytest.approx(0.5)
    assert hist.at(-3.0).speed_m_s == pytest.approx(10.0) and hist.at(-3.0).direction_rad == 0.0
    assert hist.at(9.0).direction_rad == pytest.approx(math.pi / 2)
    assert hist.at(2.0) is hist.at(50.0)  # held: the sample itself


def test_tables_are_the_wind_vectors_of_the_samples_bit_for_bit():
    # tables() makes the kernel wind vectors straight from the ship vectors (no WindOverDeck
    # objects): the same floats as wind_vector(wod_from_ship_vector(sample)), signed zeros,
    # calm samples and every quadrant included; from_wods keeps its own samples exactly
    rng = np.random.default_rng(5)
    v = rng.normal(size=(400, 3)) * np.repeat([0.01, 1.0, 30.0, 1e3], 100)[:, None]
    v[::7, :2] = 0.0
    v[::11, 1] = -0.0
    v[::13, 0] = -0.0
    hist = WindHistory(np.arange(400) * 0.05, v)
    _, _, fast = hist.tables()
    ref = np.array([wind_vector(wod_from_ship_vector(row)) for row in v])
    assert fast.shape == (400, 5) and np.array_equal(fast.view(np.int64), ref.view(np.int64))
    wod = WindOverDeck(12.0, 1.0, 0.5)
    _, _, kept = WindHistory.from_wods([0.0, 1.0], [wod, wod]).tables()
    assert np.array_equal(kept, np.array([wind_vector(wod)] * 2))


@pytest.mark.parametrize("bad,field", [
    ({"time_s": [0.0, 0.0], "air_velocity_m_s": [[1, 0, 0], [1, 0, 0]]}, "increasing"),
    ({"time_s": [0.0], "air_velocity_m_s": [[1, 0]]}, "air_velocity_m_s"),
    ({"time_s": [0.0], "air_velocity_m_s": [[math.nan, 0, 0]]}, "finite"),
])
def test_bad_history_is_refused_naming_the_field(bad, field):
    with pytest.raises(ConfigError, match=field):
        WindHistory(**bad)


@pytest.mark.parametrize("compiled", [False, True])
def test_constant_history_equals_constant_wind_exactly(rotor, compiled):
    omega = 0.35 * rotor.nominal_rotor_speed_rad_s
    results = []
    for wind in (WIND, WindHistory.constant(WIND), WindHistory.from_wods([0.0, 0.3, 0.6], [WIND] * 3)):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("linear"), compiled=compiled), roll=ROLL)
        sim.state.omega_rad_s = omega
        results.append(sim.run(constant_profile(omega, 0.6), wind))
    ref = results[0]
    for got in results[1:]:
        for key in ("max_downward_tip_deflection_m", "min_clearance_m", "droop_stop_impacts", "mode_switches",
                    "energy_removed_by_switches_j"):
            assert got.summary[key] == ref.summary[key], key
        for key, values in ref.history.items():
            np.testing.assert_array_equal(got.history[key], values, err_msg=key)


@pytest.mark.parametrize("gust", ["uniform", "step"])
def test_varying_history_compiled_matches_numpy(rotor, gust):
    omega = 0.3 * rotor.nominal_rotor_speed_rad_s
    runs = []
    for compiled in (False, True):
        settings = SimulationSettings(gust=GustModel(gust, step_transition_rad=0.2), compiled=compiled)
        sim = BladeStrikeSimulator(rotor, settings, roll=ROLL)
        sim.state.omega_rad_s = omega
        runs.append(sim.run(constant_profile(omega, 1.0), _varying()))
    ref, got = runs
    for key in ("droop_stop_impacts", "mode_switches", "strike"):
        assert got.summary[key] == ref.summary[key], key
    for key in ("max_downward_tip_deflection_m", "min_clearance_m", "energy_removed_by_switches_j"):
        assert got.summary[key] == pytest.approx(ref.summary[key], rel=1e-9, abs=1e-12), key
    n = min(ref.history["time_s"].size, got.history["time_s"].size)
    tip = ref.history["tip_deflection_m"][:n]
    assert np.max(np.abs(got.history["tip_deflection_m"][:n] - tip)) <= 1e-9 * np.max(np.abs(tip))
    # the wind matters: the same run in the history's mean wind differs
    sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel(gust, step_transition_rad=0.2)), roll=ROLL)
    sim.state.omega_rad_s = omega
    mean = sim.run(constant_profile(omega, 1.0), _varying().mean(), record=False)
    assert abs(mean.summary["max_downward_tip_deflection_m"] - ref.summary["max_downward_tip_deflection_m"]) > 1e-4


def test_history_time_counts_from_the_run_start(rotor):
    """A run started at simulator time 3 s sees the history from its own start."""
    omega = 0.3 * rotor.nominal_rotor_speed_rad_s
    peaks = []
    for start in (0.0, 3.0):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("uniform")))
        sim.state.omega_rad_s = omega
        sim.state.time_s = start
        peaks.append(sim.run(constant_profile(omega, 0.6), _varying(), record=False).summary)
    assert peaks[1]["max_downward_tip_deflection_m"] == pytest.approx(peaks[0]["max_downward_tip_deflection_m"],
                                                                      rel=1e-7)


def test_look_ahead_with_history_and_continuing_roll(rotor):
    """predict(wind=, roll=): numpy == compiled; the roll sinusoid and its hub height act."""
    profile = remaining_profile("run-up", rotor.nominal_rotor_speed_rad_s, 0.3 * rotor.nominal_rotor_speed_rad_s)
    profile = type(profile)("first 1 s", profile.time_s[:101], profile.omega_rad_s[:101])
    inputs = RotorInputs(omega_rad_s=0.3 * rotor.nominal_rotor_speed_rad_s, wind=WIND)
    found = {}
    for compiled in (False, True):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("uniform"), compiled=compiled))
        sim.state.omega_rad_s = 0.3 * rotor.nominal_rotor_speed_rad_s
        sim.state.time_s = 4.0  # the look-ahead's clock starts now, not at the simulator's zero
        found[compiled] = predict(sim, profile, inputs, wind=_varying(), roll=ROLL)
        if compiled:
            found["flat"] = predict(sim, profile, inputs, wind=_varying())
            found["no_hub"] = predict(sim, profile, inputs, wind=_varying(),
                                      roll=ShipRoll(ROLL.amplitude_rad, ROLL.period_s, ROLL.start_phase_rad, 0.0))
            found["still"] = predict(sim, profile, inputs, wind=_varying(), roll=ShipRoll())
    ref, got = found[False], found[True]
    assert got.max_downward_tip_deflection_m == pytest.approx(ref.max_downward_tip_deflection_m, rel=1e-9)
    assert got.min_clearance_m == pytest.approx(ref.min_clearance_m, rel=1e-9)
    assert got.duration_s == pytest.approx(1.0)
    assert abs(found["flat"].max_downward_tip_deflection_m - got.max_downward_tip_deflection_m) > 1e-4
    assert abs(found["no_hub"].max_downward_tip_deflection_m - got.max_downward_tip_deflection_m) > 1e-5
    # a still ShipRoll is the held zero roll, exactly
    assert found["still"].max_downward_tip_deflection_m == found["flat"].max_downward_tip_deflection_m


def test_turbulence_wind_history_is_accepted(rotor):
    """model/turbulence.py's WindHistory (times_s, velocity_m_s) drives the same run."""
    from blade_strike_ros.model.turbulence import WindHistory as TurbulenceHistory

    mine = _varying()
    theirs = TurbulenceHistory(mine.time_s, mine.air_velocity_m_s)
    omega = 0.3 * rotor.nominal_rotor_speed_rad_s
    found = []
    for wind in (mine, theirs):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("uniform")))
        sim.state.omega_rad_s = omega
        found.append(sim.run(constant_profile(omega, 0.4), wind, record=False).summary)
    assert found[0]["max_downward_tip_deflection_m"] == found[1]["max_downward_tip_deflection_m"]
