"""Batched stepper (model/ensemble.py): members equal single runs, events and maxima."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.ensemble import run_member, run_members
from blade_strike_ros.model.environment import (
    KNOT_M_S,
    GustModel,
    ShipRoll,
    WindOverDeck,
    ship_vector_from_wod,
)
from blade_strike_ros.model.profiles import RotorSpeedProfile, constant_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import (
    BladeStrikeSimulator,
    RotorInputs,
    SimulationSettings,
    predict,
)
from blade_strike_ros.model.wind_history import WindHistory

FIELDS = ("droop_stop_impacts", "mode_switches", "strike")
MAXIMA = ("min_clearance_m", "max_downward_tip_deflection_m", "energy_removed_by_switches_j",
          "time_of_min_clearance_s", "time_of_max_downward_s", "simulated_time_s")


@pytest.fixture(scope="module")
def rotor(h46_path):
    return load_rotor_config(h46_path)


def _profile(rotor) -> RotorSpeedProfile:
    """1 s at 35 % speed, stops out (the blades lift off and land: contacts and swaps)."""
    return constant_profile(0.35 * rotor.nominal_rotor_speed_rad_s, 1.0)


def _history(speed_kn: float, dir_deg: float, seed: int) -> WindHistory:
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 1.0, 0.05)
    mean = ship_vector_from_wod(WindOverDeck(speed_kn * KNOT_M_S, math.radians(dir_deg)))
    return WindHistory(t, mean + 3.0 * rng.standard_normal((t.size, 3)))


def _members():
    winds = [WindOverDeck(40 * KNOT_M_S, math.radians(90)), _history(45, 60, 1), _history(30, 270, 2),
             _history(50, 90, 3), WindOverDeck(10 * KNOT_M_S, 0.3, -1.0)]
    rolls = [None, ShipRoll(math.radians(4), 7.0, 0.2, 10.0), (0.03, -0.02), ShipRoll(math.radians(6), 9.0, 2.0, 8.0),
             ShipRoll()]
    return winds, rolls


def assert_same_run(got, want) -> None:
    """Same events (impacts, mode switches, strike) and maxima, their times etc. within 1e-9."""
    for key in FIELDS:
        assert getattr(got, key) == getattr(want, key), key
    for key in MAXIMA:
        assert getattr(got, key) == pytest.approx(getattr(want, key), rel=1e-9, abs=1e-9), key


def _sim(rotor, aero="quasi-steady-nonlinear", compiled=True):
    settings = SimulationSettings(aero_model=aero, gust=GustModel("linear"), compiled=compiled)
    sim = BladeStrikeSimulator(rotor, settings, roll=ShipRoll(math.radians(3), 8.0, 0.0, 10.0))
    sim.state.omega_rad_s = 0.35 * rotor.nominal_rotor_speed_rad_s
    sim.state.time_s = 2.0  # members count time from their own start
    return sim


@pytest.mark.parametrize("aero", ["quasi-steady-nonlinear", "leishman-beddoes"])
def test_batched_members_equal_single_runs(rotor, aero):
    sim = _sim(rotor, aero)
    profile = _profile(rotor)
    winds, rolls = _members()
    batch = run_members(sim, profile, winds, rolls)
    assert len(batch.members) == len(winds) and batch.wall_time_s > 0
    assert sum(m.mode_switches for m in batch.members) > 0  # events covered
    singly = run_members(sim, profile, winds, rolls, batched=False)
    for got, one, wind, roll in zip(batch.members, singly.members, winds, rolls):
        single = run_member(sim, profile, wind, roll)
        assert one == single  # the same code per member: bit for bit
        assert_same_run(got, single)  # lock-step (every aero model): to rounding, same events
    # the numpy reference path agrees to rounding
    ref = run_members(_sim(rotor, aero, compiled=False), profile, winds, rolls)
    for got, want in zip(batch.members, ref.members):
        assert_same_run(got, want)
    # members differ: each has its own wind and roll
    assert len({m.max_downward_tip_deflection_m for m in batch.members}) == len(winds)
    assert sim.state.time_s == 2.0  # the simulator is not touched


def test_member_equals_predict_and_threads_do_not_change_results(rotor):
    sim = _sim(rotor)
    profile = _profile(rotor)
    winds, rolls = _members()
    one, two = (run_members(sim, profile, winds, rolls, threads=n, batched=False) for n in (1, 2))
    assert one.members == two.members and two.threads == 2
    for got, want in zip(run_members(sim, profile, winds, rolls, threads=2).members, one.members):
        assert_same_run(got, want)  # lock-step in two groups
    roll = rolls[1]
    look = predict(sim, profile, RotorInputs(0.0, WindOverDeck(0.0, 0.0)), wind=winds[1], roll=roll)
    assert one.members[1].min_clearance_m == look.min_clearance_m
    assert one.members[1].max_downward_tip_deflection_m == look.max_downward_tip_deflection_m


def test_wind_ensemble_object_is_accepted(rotor):
    """An ensemble with times_s (N,) and velocity_m_s (M, N, 3), as model/turbulence.py makes."""
    @dataclasses.dataclass(frozen=True)
    class Ensemble:
        times_s: np.ndarray
        velocity_m_s: np.ndarray

    hists = [_history(40, 90, s) for s in range(3)]
    ens = Ensemble(hists[0].time_s, np.stack([h.air_velocity_m_s for h in hists]))
    sim = _sim(rotor)
    a = run_members(sim, _profile(rotor), ens, ShipRoll())
    b = run_members(sim, _profile(rotor), hists, ShipRoll())
    assert a.members == b.members


def test_bad_member_inputs_are_refused(rotor):
    sim = _sim(rotor)
    with pytest.raises(ConfigError, match="rolls"):
        run_members(sim, _profile(rotor), [WindOverDeck(1.0, 0.0)] * 2, [ShipRoll()])
    with pytest.raises(ConfigError, match="winds"):
        run_members(sim, _profile(rotor), [])
    with pytest.raises(ConfigError, match="threads"):
        run_members(sim, _profile(rotor), [WindOverDeck(1.0, 0.0)], threads=0)


@pytest.mark.parametrize("speed_kn", [10.0, 30.0])
def test_droop_extension_wait_is_the_same_on_both_steppers(rotor, speed_kn):
    """Stop rule 2's wait after Omega_DS: compiled (batched) equals the numpy reference."""
    omega0 = rotor.nominal_rotor_speed_rad_s
    # from the steady state at 70 % speed through Omega_DS (60 %) down to 40 % in 2 s
    times = np.array([0.0, 2.0])
    profile = RotorSpeedProfile("run-down", times, np.array([0.7, 0.4]) * omega0)
    wind = WindOverDeck(speed_kn * KNOT_M_S, math.radians(90))
    waits = []
    for compiled in (True, False):
        settings = SimulationSettings(gust=GustModel("uniform", alpha_w_rad=math.radians(15.0)),
                                      compiled=compiled)
        sim = BladeStrikeSimulator(rotor, settings)
        sim.reset_steady(0.7 * omega0, wind)
        assert not sim.state.stops.droop_extended.any()
        single = run_member(sim, profile, wind)
        waits.append(single.droop_extension_wait_s)
        if compiled:
            batch = run_members(sim, profile, [wind, wind])
            assert [m.droop_extension_wait_s for m in batch.members] == [waits[0]] * 2
    assert waits[0] > 0.0
    assert waits[0] == pytest.approx(waits[1], abs=2.5e-3)  # one step
    assert waits[0] <= 2.0 - 2.0 / 3.0 + 1e-9  # at most until the end (Omega_DS at 2/3 s)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_branch_continues_from_its_member_state_at_the_split(rotor, compiled):
    """run_branched: a branch is the member run to the split, then on with the branch's wind.

    Its member's own wind as a branch gives the unsplit member bit for bit; a branch whose
    wind equals the member's before the split and differs after gives the single run of that
    wind (so the state at the split was carried over exactly), on both steppers."""
    from blade_strike_ros.model.ensemble import run_branched, split_profile

    sim = _sim(rotor, compiled=compiled)
    profile = _profile(rotor)
    profile = RotorSpeedProfile("fine", np.linspace(0.0, 1.0, 21), np.interp(np.linspace(0.0, 1.0, 21), profile.time_s,
                                                                             profile.omega_rad_s))
    own = [_history(40, 90, 1), _history(45, 60, 2)]
    other = []
    for w in own:
        v = np.array(w.air_velocity_m_s)
        v[w.time_s > 0.5] += 5.0  # after the split only
        other.append(WindHistory(w.time_s, v))
    rolls = [ShipRoll(math.radians(4), 7.0, 0.2, 10.0), (0.03, -0.02)]
    assert split_profile(profile, 0.52) == 10  # the sample at 0.5 s
    branches = [[own[0], other[0]], [own[1], other[1]]]
    run = run_branched(sim, profile, own, rolls, 0.52, branches, batched=False)
    assert run.split_time_s == pytest.approx(0.5)
    whole = run_members(sim, profile, own, rolls, batched=False)
    lock = run_branched(sim, profile, own, rolls, 0.52, branches)  # lock-step kernel: to rounding
    for m in range(2):
        assert run.branches[m][0] == whole.members[m]
        assert run.branches[m][1] == run_member(sim, profile, other[m], rolls[m])
        assert run.branches[m][1] != run.branches[m][0]
        for got, want in zip(lock.branches[m], run.branches[m]):
            assert_same_run(got, want)
    with pytest.raises(ConfigError, match="branch_winds"):
        run_branched(sim, profile, own, rolls, 0.5, [[own[0]]])
    with pytest.raises(ConfigError, match="at least one branch"):
        run_branched(sim, profile, own, rolls, 0.5, [[own[0]], []])
    with pytest.raises(ConfigError, match="split_time_s"):
        run_branched(sim, profile, own, rolls, math.nan, [[own[0]], [own[1]]])
