"""Lock-step kernel of many members (model/batched_kernels.py) against the single-run kernels."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blade_strike_ros.model import batched_kernels as bk
from blade_strike_ros.model import kernels as kn
from blade_strike_ros.model.ensemble import run_members
from blade_strike_ros.model.environment import KNOT_M_S, GustModel, ShipRoll, WindOverDeck, ship_vector_from_wod
from blade_strike_ros.model.profiles import RotorSpeedProfile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings
from blade_strike_ros.model.wind_history import WindHistory, wind_vector

FIELDS = ("droop_stop_impacts", "mode_switches", "strike")
MAXIMA = ("min_clearance_m", "max_downward_tip_deflection_m", "energy_removed_by_switches_j",
          "time_of_min_clearance_s", "time_of_max_downward_s", "simulated_time_s", "droop_extension_wait_s")


@pytest.fixture(scope="module")
def rotor(h46_path):
    return load_rotor_config(h46_path)


@pytest.mark.parametrize(("aero", "gust"), [("quasi-steady-nonlinear", GustModel("linear")),
                                            ("quasi-steady-linear", GustModel("step")),
                                            ("quasi-steady-nonlinear", GustModel("uniform", alpha_w_rad=0.2))])
def test_batched_air_loads_equal_the_single_run_kernel(rotor, aero, gust):
    """Member by member, the batched section loads are those of kernels._air_loads_qs to rounding.

    Members in all three mode sets (blades grouped by mode set by ``_pair_order``: the modal
    sums and generalised loads shared by four blades, the rest of a group blade by blade), at low and high rotor
    speed (so the static-table blend w > 0 is taken at many stations: reverse flow, stall, low
    speed) and with roll; only the active members' loads are written.
    """
    sim = BladeStrikeSimulator(rotor, SimulationSettings(aero_model=aero, gust=gust))
    cs = sim.compiled_stepper
    p, geo = cs.p, cs.geometry
    n_blades, n_modes = cs._shape
    n_st = geo[1].size
    rng = np.random.default_rng(7)
    n_g = 7
    e = 0.02 * rng.standard_normal((n_g, n_blades, n_modes))
    ed = 0.5 * rng.standard_normal((n_g, n_blades, n_modes))
    basis = rng.integers(0, 3, (n_g, n_blades))
    basis[[1, 2, 4]] = basis[0]  # four active members in one mode set per blade: the shared passes
    omegas = rotor.nominal_rotor_speed_rad_s * np.array([0.02, 0.1, 0.3, 0.6, 1.0, 0.45, 0.8])
    psis = rng.uniform(-10.0, 10.0, n_g)
    rolls = rng.uniform(-0.1, 0.1, n_g)
    rates = rng.uniform(-0.1, 0.1, n_g)
    hubs = rng.uniform(0.0, 10.0, n_g)
    winds = np.array([wind_vector(WindOverDeck(rng.uniform(0.0, 30.0), rng.uniform(0.0, 2.0 * math.pi), rng.uniform(-2.0, 2.0)))
                      for _ in range(n_g)])
    act = np.array([0, 1, 2, 4, 5, 6], dtype=np.int64)
    gen = np.full((n_g, n_blades, n_modes), np.nan)
    pm, pb = np.empty(n_g * n_blades, dtype=np.int64), np.empty(n_g * n_blades, dtype=np.int64)
    starts = np.empty(cs.structure[12].shape[0] + 2, dtype=np.int64)
    bk._pair_order(act, act.size, basis, pm, pb, starts)
    n_bases = starts.size - 2
    assert starts[0] == 0 and starts[n_bases] == act.size * n_blades  # every active pair once, grouped by basis
    assert sorted(zip(pm[:starts[n_bases]], pb[:starts[n_bases]])) == [(m, b) for m in act for b in range(n_blades)]
    for g in range(n_bases):
        assert all(basis[pm[i], pb[i]] == g for i in range(starts[g], starts[g + 1]))
    no_lb = np.zeros((n_g, kn.LB_FIELDS, 1, 1))
    bk._air_loads_batch(act, act.size, e, ed, pm, pb, starts, omegas, psis, rolls, rates, hubs, winds, p, geo,
                        np.empty((2, n_g)), gen, no_lb, no_lb.copy(), np.zeros(n_g), np.zeros(n_g), False, False)
    assert np.isnan(gen[3]).all()  # not active: untouched
    phase, st_r, st_x, st_dr, st_twist, sw_all, _, sp_all, _, _, table, se_t, sed_t, off = geo
    vs = np.empty((kn.SCRATCH_ROWS, max(2 * n_st, n_modes)))
    for m in act:
        want = np.empty((n_blades, n_modes))
        kn._air_loads_qs(e[m], ed[m], basis[m], omegas[m], psis[m], rolls[m], rates[m], hubs[m], winds[m], p, phase,
                         st_r, st_x, st_dr, st_twist, sw_all, sp_all, se_t, sed_t, off, table, want, vs)
        assert np.abs(want).max() > 0.0
        np.testing.assert_allclose(gen[m], want, rtol=0.0, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("zero_step", [False, True])
def test_batched_leishman_beddoes_loads_and_state_equal_the_single_run_kernel(rotor, zero_step):
    """Member by member, the batched L-B section loads and the L-B state after the stage are
    those of kernels._air_loads_lb to rounding (the section arithmetic is the single run's
    kernels._lb_sections): members in all three mode sets, at low and high rotor speed, with
    their own stage steps (one of zero length: the first RK4 stage) and histories (one member
    not started, one in dynamic stall with a vortex on the chord)."""
    sim = BladeStrikeSimulator(rotor, SimulationSettings(aero_model="leishman-beddoes", gust=GustModel("linear")))
    cs = sim.compiled_stepper
    p, geo = cs.p, cs.geometry
    n_blades, n_modes = cs._shape
    n_st = geo[1].size
    rng = np.random.default_rng(11)
    n_g = 6
    e = 0.02 * rng.standard_normal((n_g, n_blades, n_modes))
    ed = 0.5 * rng.standard_normal((n_g, n_blades, n_modes))
    basis = rng.integers(0, 3, (n_g, n_blades))
    basis[[1, 2, 4]] = basis[0]
    omegas = rotor.nominal_rotor_speed_rad_s * np.array([0.05, 0.3, 0.6, 1.0, 0.45, 0.8])
    psis = rng.uniform(-10.0, 10.0, n_g)
    rolls = rng.uniform(-0.1, 0.1, n_g)
    rates = rng.uniform(-0.1, 0.1, n_g)
    hubs = rng.uniform(0.0, 10.0, n_g)
    winds = np.array([wind_vector(WindOverDeck(rng.uniform(0.0, 30.0), rng.uniform(0.0, 2.0 * math.pi), 0.5))
                      for _ in range(n_g)])
    # L-B histories: small lags, a few stations stalled with the vortex running
    lb = np.zeros((n_g, kn.LB_FIELDS, n_blades, n_st))
    lb[:, 0] = rng.uniform(-0.3, 0.3, (n_g, n_blades, n_st))
    lb[:, 1:3] = 0.01 * rng.standard_normal((n_g, 2, n_blades, n_st))
    lb[:, 3] = rng.uniform(-1.5, 1.5, (n_g, n_blades, n_st))
    lb[:, 4] = 0.05 * rng.standard_normal((n_g, n_blades, n_st))
    lb[:, 5] = rng.uniform(0.1, 1.0, (n_g, n_blades, n_st))
    lb[:, 6] = 0.05 * rng.standard_normal((n_g, n_blades, n_st))
    lb[:, 7:9] = 0.1 * rng.standard_normal((n_g, 2, n_blades, n_st))
    lb[:, 9] = rng.uniform(0.0, 15.0, (n_g, n_blades, n_st))
    lb[:, 10] = rng.integers(0, 2, (n_g, n_blades, n_st))
    started = np.array([1.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    dts_stage = np.zeros(n_g) if zero_step else np.array([1e-3, 2e-3, 5e-4, 1e-3, 2e-3, 1e-3])
    act = np.array([0, 1, 2, 4, 5], dtype=np.int64)
    gen = np.full((n_g, n_blades, n_modes), np.nan)
    lb_out = np.full_like(lb, np.nan)
    pm, pb = np.empty(n_g * n_blades, dtype=np.int64), np.empty(n_g * n_blades, dtype=np.int64)
    starts = np.empty(cs.structure[12].shape[0] + 2, dtype=np.int64)
    bk._pair_order(act, act.size, basis, pm, pb, starts)
    bk._air_loads_batch(act, act.size, e, ed, pm, pb, starts, omegas, psis, rolls, rates, hubs, winds, p, geo,
                        np.empty((2, n_g)), gen, lb, lb_out, started, dts_stage, zero_step, True)
    assert np.isnan(gen[3]).all() and np.isnan(lb_out[3]).all()  # not active: untouched
    phase, st_r, st_x, st_dr, st_twist, sw_all, _, sp_all, _, _, table, se_t, sed_t, off = geo
    vs = np.empty((kn.SCRATCH_ROWS, max(2 * n_st, n_modes)))
    stalled = 0
    for m in act:
        want = np.empty((n_blades, n_modes))
        want_lb = np.empty_like(lb[m])
        kn._air_loads_lb(e[m], ed[m], basis[m], omegas[m], psis[m], rolls[m], rates[m], hubs[m], winds[m], p, phase,
                         st_r, st_x, st_dr, st_twist, sw_all, sp_all, se_t, sed_t, off, table, lb[m],
                         bool(started[m]), float(dts_stage[m]), want_lb, True, want, vs)
        assert np.abs(want).max() > 0.0
        np.testing.assert_allclose(gen[m], want, rtol=0.0, atol=1e-12 * np.abs(want).max())
        np.testing.assert_allclose(lb_out[m], want_lb, rtol=1e-12, atol=1e-14)
        stalled += int(np.sum(want_lb[10] > 0.5))
    assert stalled > 0  # the dynamic-stall branch is taken


def _history(speed_kn: float, dir_deg: float, seed: int, n: int) -> WindHistory:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.5, n)
    mean = ship_vector_from_wod(WindOverDeck(speed_kn * KNOT_M_S, math.radians(dir_deg)))
    return WindHistory(t, mean + 4.0 * rng.standard_normal((t.size, 3)))


@pytest.mark.parametrize(("aero", "gust", "aerodynamics"), [("quasi-steady-nonlinear", "linear", True),
                                                            ("quasi-steady-linear", "step", True),
                                                            ("leishman-beddoes", "linear", True),
                                                            ("quasi-steady-nonlinear", "none", False)])
def test_lock_step_members_equal_single_runs(rotor, aero, gust, aerodynamics):
    """Whole runs through contacts, lift-offs and mode swaps (speed rising through 20-45 %).

    Members with constant winds and wind histories of different lengths, their own rolls; on
    one and two threads. Each equals its single run (the reference path, one ``simulate`` per
    member): the same impacts, mode switches and strike, and maxima, their times, the removed
    energy and the stop-extension wait within 1e-9.
    """
    settings = SimulationSettings(aero_model=aero, gust=GustModel(gust), aerodynamics=aerodynamics)
    sim = BladeStrikeSimulator(rotor, settings)
    omega0 = rotor.nominal_rotor_speed_rad_s
    sim.state.omega_rad_s = 0.2 * omega0
    profile = RotorSpeedProfile("rise", np.array([0.0, 0.7, 1.5]), np.array([0.2, 0.45, 0.3]) * omega0)
    winds = [WindOverDeck(40 * KNOT_M_S, math.radians(90)), _history(45, 60, 1, 20), _history(30, 270, 2, 200),
             _history(50, 120, 3, 7), WindOverDeck(15 * KNOT_M_S, 0.3, -1.0)]
    rolls = [None, ShipRoll(math.radians(4), 7.0, 0.2, 10.0), (0.03, -0.02), ShipRoll(math.radians(6), 9.0, 2.0, 8.0),
             ShipRoll()]
    ref = run_members(sim, profile, winds, rolls, threads=1, batched=False)
    assert sum(m.mode_switches for m in ref.members) > 10 and sum(m.droop_stop_impacts for m in ref.members) > 0
    if aerodynamics:  # members differ (without air loads, wind and roll do not act)
        assert len({m.min_clearance_m for m in ref.members}) == len(winds)
    for threads in (1, 2):
        run = run_members(sim, profile, winds, rolls, threads=threads)
        assert run.threads == threads
        for got, want in zip(run.members, ref.members):
            for key in FIELDS:
                assert getattr(got, key) == getattr(want, key), key
            for key in MAXIMA:
                assert getattr(got, key) == pytest.approx(getattr(want, key), rel=1e-9, abs=1e-9), key


def test_the_lock_step_kernel_is_used_for_every_aero_model(rotor):
    for aero in ("quasi-steady-nonlinear", "quasi-steady-linear", "leishman-beddoes"):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(aero_model=aero))
        assert bk.batchable(sim.compiled_stepper.p)
    off = BladeStrikeSimulator(rotor, SimulationSettings(aero_model="leishman-beddoes", aerodynamics=False))
    assert bk.batchable(off.compiled_stepper.p)


def test_batched_acceleration_equals_the_single_run_kernel_bit_for_bit(rotor):
    """_acceleration_batch forms K0 + Omega^2 K2 once for members at the same rotor speed: the
    same products as kernels._acceleration, so the same accelerations bit for bit (members in
    all three bases, on and off the stops, damper on and off); at different speeds it takes
    the single-member kernel."""
    settings = SimulationSettings(gust=GustModel("linear"))
    cs = BladeStrikeSimulator(rotor, settings).compiled_stepper
    struct = cs.structure
    p = cs.p._replace(stops=cs.p.stops._replace(structural_damping=0.03, damper=2.0e4))  # both terms on
    n_blades, n_modes = cs._shape
    rng = np.random.default_rng(3)
    n_g = 5
    e = 0.02 * rng.standard_normal((n_g, n_blades, n_modes))
    ed = 0.5 * rng.standard_normal((n_g, n_blades, n_modes))
    contact = rng.integers(0, 3, (n_g, n_blades))
    basis = contact.copy()
    damper = rng.integers(0, 2, (n_g, n_blades)).astype(float)
    gen = rng.standard_normal((n_g, n_blades, n_modes))
    act = np.arange(n_g, dtype=np.int64)
    n_bases = struct[12].shape[0]
    for oms in (np.full(n_g, 20.0), np.linspace(5.0, 25.0, n_g)):
        out = np.empty((n_g, n_blades, n_modes))
        bk._acceleration_batch(act, n_g, e, ed, basis, oms, contact, damper, p, struct, gen,
                               np.empty((n_bases, n_modes, n_modes)), np.empty((2, n_bases, n_modes)),
                               np.empty(n_modes), out)
        for m in range(n_g):
            want = np.empty((n_blades, n_modes))
            kn._acceleration(e[m], ed[m], basis[m], oms[m], contact[m], damper[m], p, struct[0], struct[12],
                             struct[13], struct[3], struct[4], struct[5], struct[6], struct[11], gen[m],
                             np.empty(n_modes), want)
            assert np.array_equal(out[m], want)


@pytest.mark.parametrize("case", ["run-down through the droop-stop speed", "flap-stop hits at high wind"])
def test_lock_step_members_equal_single_runs_in_event_heavy_runs(rotor, case):
    """Event-heavy members: the steps with a contact or lift-off are redone by the single-run
    event code (secant to the event, mode-set swap, sub-steps) from the lock-step trial.

    A run-down from 70 % to 10 % of the nominal speed through Omega_DS (60 %) in a step gust,
    from the steady response with the stops retracted: the droop stops extend (rule 2) and the
    blades hit them; and a slow run-up (15 -> 30 %) from the droop stops in 55-60 kn winds in a
    linear gust: the blades fly up onto the flap stops. Members with constant winds and
    histories, their own rolls; on one and two threads. Each equals its single run: the same
    impacts, mode switches and strike, maxima and their times within 1e-9.
    """
    omega0 = rotor.nominal_rotor_speed_rad_s
    if case.startswith("run-down"):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("step")))
        sim.reset_steady(0.7 * omega0, WindOverDeck(45 * KNOT_M_S, math.radians(90)), settle_s=0.3)
        profile = RotorSpeedProfile("down", np.array([0.0, 1.0, 2.0]), np.array([0.7, 0.45, 0.1]) * omega0)
        winds = [WindOverDeck(45 * KNOT_M_S, math.radians(90)), _history(55, 60, 4, 30), _history(40, 300, 5, 90),
                 WindOverDeck(60 * KNOT_M_S, math.radians(120))]
    else:
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=GustModel("linear")))
        sim.reset_static()
        sim.state.omega_rad_s = 0.15 * omega0
        profile = RotorSpeedProfile("slow", np.array([0.0, 1.5]), np.array([0.15, 0.3]) * omega0)
        winds = [WindOverDeck(60 * KNOT_M_S, math.radians(30)), _history(55, 270, 6, 40), _history(60, 90, 7, 12),
                 WindOverDeck(58 * KNOT_M_S, math.radians(240))]
        contact = sim.copy().run(profile, winds[0]).history["contact"]
        assert (contact == 2).sum() > 10  # on the flap stop
    rolls = [None, ShipRoll(math.radians(5), 8.0, 0.4, 10.0), (0.02, 0.03), ShipRoll(math.radians(3), 6.0, 1.0, 9.0)]
    ref = run_members(sim, profile, winds, rolls, threads=1, batched=False)
    assert min(m.mode_switches for m in ref.members) >= 5 and sum(m.droop_stop_impacts for m in ref.members) >= 5
    for threads in (1, 2):
        run = run_members(sim, profile, winds, rolls, threads=threads)
        for got, want in zip(run.members, ref.members):
            for key in FIELDS:
                assert getattr(got, key) == getattr(want, key), key
            for key in MAXIMA:
                assert getattr(got, key) == pytest.approx(getattr(want, key), rel=1e-9, abs=1e-9), key
